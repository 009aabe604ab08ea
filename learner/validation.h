// Validation during training (checkpoint.validate_every_updates): every N
// updates the deterministic policy runs on held-out cases exactly as
// `crowdrl eval` runs it (env::RunEpisodes, policy::LearnedRobotPolicy), and
// its success rate is what best.pt is chosen by. The cases are seeds
// checkpoint.validation_first_seed + k (425 + k unless set), disjoint from
// the test cases by config validation, so selecting a checkpoint never looks
// at a test case.
#ifndef CROWDRL_LEARNER_VALIDATION_H_
#define CROWDRL_LEARNER_VALIDATION_H_

#include <cstdint>
#include <string>
#include <vector>

#include "crowdrl/v1/config.pb.h"
#include "env/evaluate.h"
#include "env/params.h"
#include "learner/best_tracker.h"
#include "policy/networks.h"

namespace crowdrl::learner {

class Validator {
 public:
  // `config` must have passed ValidateRunConfig.
  explicit Validator(const v1::RunConfig& config);

  bool enabled() const { return every_ > 0; }
  // True after every validate_every_updates-th update.
  bool Due(int64_t updates) const { return every_ > 0 && updates > 0 && updates % every_ == 0; }
  int cases() const { return static_cast<int>(seeds_.size()); }
  uint32_t first_seed() const { return seeds_.empty() ? 0 : seeds_.front(); }

  // Runs every validation case with the Gaussian's mean on the calling
  // thread, whose LibTorch intra-op threads it sets to 1 (the learner calls
  // it on a thread of its own, beside training). Leaves `net` in eval mode.
  env::EvalMetrics Run(const policy::ActorCritic& net) const;

  // validation.csv: its header and one row.
  static const char* CsvHeader();
  static std::string CsvRow(int64_t update, int64_t env_steps, const env::EvalMetrics& m,
                            double seconds);

 private:
  int every_ = 0;
  env::EnvParams params_;
  env::RewardParams reward_;
  std::vector<uint32_t> seeds_;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_VALIDATION_H_
