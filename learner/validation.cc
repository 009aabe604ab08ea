#include "learner/validation.h"

#include <cmath>
#include <memory>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "config/config.h"
#include "config/env_params.h"
#include "env/seeds.h"
#include "policy/learned_robot_policy.h"

namespace crowdrl::learner {
namespace {

// A cell of validation.csv: empty when undefined (no success: no NT or PL).
std::string Cell(double v) { return std::isfinite(v) ? absl::StrFormat("%.9g", v) : ""; }

}  // namespace

Validator::Validator(const v1::RunConfig& config)
    : every_(config.checkpoint().validate_every_updates()),
      params_(ToEnvParams(config.env())),
      reward_(ToRewardParams(config.reward())) {
  if (every_ <= 0) return;
  // Distinct cases (the "crowdrl" protocol); the range is checked by config.
  const uint32_t first = FirstValidationSeed(config.checkpoint());
  for (int k = 0; k < config.checkpoint().validation_cases(); ++k) seeds_.push_back(first + k);
}

env::EvalMetrics Validator::Run(const policy::ActorCritic& net) const {
  env::EvalOptions options;
  options.threads = 1;
  // One intra-op thread, as `crowdrl eval`'s workers run: the same weights on
  // the same cases give the same episodes there and here.
  torch::set_num_threads(1);
  const env::RobotPolicyFactory factory = [&net]() -> std::unique_ptr<env::RobotPolicy> {
    return std::make_unique<policy::LearnedRobotPolicy>(net);
  };
  return env::SummarizeEpisodes(env::RunEpisodes(params_, reward_, seeds_, factory, options));
}

const char* Validator::CsvHeader() {
  return "update,env_steps,cases,success_rate,collision_rate,timeout_rate,nav_time_s,"
         "path_length_m,intrusion_ratio,social_distance_m,mean_return,seconds";
}

std::string Validator::CsvRow(int64_t update, int64_t env_steps, const env::EvalMetrics& m,
                              double seconds) {
  return absl::StrCat(update, ",", env_steps, ",", m.episodes, ",", Cell(m.success_rate), ",",
                      Cell(m.collision_rate), ",", Cell(m.timeout_rate), ",", Cell(m.nav_time),
                      ",", Cell(m.path_length), ",", Cell(m.intrusion_ratio), ",",
                      Cell(m.social_distance), ",", Cell(m.mean_return), ",",
                      absl::StrFormat("%.3f", seconds), "\n");
}

}  // namespace crowdrl::learner
