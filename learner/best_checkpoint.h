// checkpoints/best.pt and best.json: which weights of a run are its best.
// With checkpoint.validate_every_updates, a copy of the weights is scored on
// the held-out validation cases every N updates and after the last one, on a
// thread of its own so that training and the actors go on meanwhile; best.pt
// is the copy with the highest validation success rate. Without validation,
// best.pt is the weights after the update where the moving average of the
// training return (checkpoint.best_window) peaked. Both survive --resume.
// Learner thread only.
#ifndef CROWDRL_LEARNER_BEST_CHECKPOINT_H_
#define CROWDRL_LEARNER_BEST_CHECKPOINT_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "crowdrl/v1/config.pb.h"
#include "crowdrl/v1/learner.pb.h"
#include "crowdrl/v1/results.pb.h"
#include "learner/best_tracker.h"
#include "learner/checkpoint.h"
#include "learner/run_directory.h"
#include "learner/validation.h"
#include "policy/networks.h"

namespace crowdrl::learner {

class BestCheckpoint {
 public:
  // `config` must have passed ValidateRunConfig; `dir` outlives this.
  BestCheckpoint(const v1::RunConfig& config, const RunDirectory& dir);
  ~BestCheckpoint();  // waits for a validation still running; its result is lost

  bool by_validation() const { return validator_.enabled(); }
  // validation.csv's header, or null without validation.
  const char* validation_header() const {
    return by_validation() ? Validator::CsvHeader() : nullptr;
  }
  // After a resume: the best so far stays the bar to beat when it was chosen
  // the way this run chooses (a run that turns validation on or off at resume
  // starts its best afresh). Says what it found on stderr.
  void Restore();
  // After each update: `net` and `counters` as they now are, `episodes` the
  // ones its batch finished. Writes best.pt when the training return's
  // average improved, or starts a validation when one is due (and records
  // the previous one once it is done).
  absl::Status AfterUpdate(policy::ActorCritic net, const TrainingCounters& counters,
                           const std::vector<v1::EpisodeOutcome>& episodes);
  // Waits for a running validation and records it: validation.csv, and
  // best.pt when it scores best.
  absl::Status Finish() { return FinishValidation(/*wait=*/true); }
  // Waits for a running validation and drops its result (the run failed).
  void Abandon();

  // The update best.pt holds (-1: none yet).
  int64_t update() const { return update_; }
  // summary.json's best_* fields.
  void AddSummaryFields(v1::RunSummary* summary) const;

 private:
  absl::Status MaybeWriteByReturn(policy::ActorCritic net,
                                  const TrainingCounters& counters);
  absl::Status StartValidation(policy::ActorCritic net, const TrainingCounters& counters);
  absl::Status FinishValidation(bool wait);
  // best.pt (`net` at `counters`), then best.json with `score` (the fields of
  // the selection); both atomic, so a reader sees a complete pair or the
  // previous one.
  absl::Status Write(policy::ActorCritic net, const TrainingCounters& counters,
                     const std::function<void(v1::BestCheckpointInfo*)>& score);

  const v1::RunConfig& config_;
  const RunDirectory& dir_;
  BestTracker by_return_;  // checkpoint.best_window
  Validator validator_;    // checkpoint.validate_every_updates
  int64_t update_ = -1;
  std::optional<ValidationScore> best_validation_;  // of best.pt, validation on
  // The validation running beside training; until `done`, its thread alone
  // touches `net` and `metrics`.
  struct Running {
    std::thread thread;
    policy::ActorCritic net{nullptr};  // the weights of `counters`, reused
    TrainingCounters counters;
    std::atomic<bool> done{false};
    env::EvalMetrics metrics;
    double seconds = 0.0;
  };
  Running running_;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_BEST_CHECKPOINT_H_
