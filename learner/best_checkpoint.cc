#include "learner/best_checkpoint.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "common/status_macros.h"
#include "common/stopwatch.h"
#include "policy/policy.h"
#include "policy/weights.h"

namespace crowdrl::learner {

BestCheckpoint::BestCheckpoint(const v1::RunConfig& config, const RunDirectory& dir)
    : config_(config), dir_(dir), by_return_(config.checkpoint().best_window()),
      validator_(config) {}

BestCheckpoint::~BestCheckpoint() { Abandon(); }

void BestCheckpoint::Abandon() {
  if (running_.thread.joinable()) running_.thread.join();
}

void BestCheckpoint::Restore() {
  absl::StatusOr<BestInfo> best = dir_.ReadBestInfo();
  if (!best.ok()) {
    if (!absl::IsNotFound(best.status())) {
      std::fprintf(stderr, "crowdrl learner: warning: %s; the best checkpoint starts afresh\n",
                   std::string(best.status().message()).c_str());
    }
    return;
  }
  if (by_validation() && best->validation.has_value()) {
    best_validation_ = best->validation;
    update_ = best->update;
    std::fprintf(stderr,
                 "crowdrl learner: best checkpoint so far: update %lld, validation success "
                 "rate %.3f\n",
                 static_cast<long long>(update_), best->validation->success_rate);
  } else if (!by_validation() && best->mean_return.has_value()) {
    by_return_.RestoreBest(*best->mean_return);
    update_ = best->update;
    std::fprintf(stderr,
                 "crowdrl learner: best checkpoint so far: update %lld, mean return %.3f\n",
                 static_cast<long long>(update_), *best->mean_return);
  } else {
    std::fprintf(stderr,
                 "crowdrl learner: the best checkpoint so far was chosen %s validation; "
                 "this run selects %s it, so best.pt starts afresh\n",
                 best->validation.has_value() ? "by" : "without",
                 by_validation() ? "by" : "without");
  }
}

absl::Status BestCheckpoint::AfterUpdate(policy::ActorCritic net,
                                         const TrainingCounters& counters,
                                         const std::vector<v1::EpisodeOutcome>& episodes) {
  for (const v1::EpisodeOutcome& e : episodes) by_return_.Add(e.episode_return());
  if (!by_validation()) return MaybeWriteByReturn(net, counters);
  CROWDRL_RETURN_IF_ERROR(FinishValidation(/*wait=*/false));
  // Every N updates, and the final weights too.
  if (validator_.Due(counters.updates) ||
      counters.env_steps >= config_.ppo().total_env_steps()) {
    return StartValidation(net, counters);
  }
  return absl::OkStatus();
}

absl::Status BestCheckpoint::MaybeWriteByReturn(policy::ActorCritic net,
                                                const TrainingCounters& counters) {
  if (!by_return_.TakeImprovement()) return absl::OkStatus();
  return Write(net, counters, [this](v1::BestCheckpointInfo* info) {
    info->set_selected_by("training_return");
    info->set_mean_return(by_return_.best());
    info->set_window(by_return_.window());
  });
}

absl::Status BestCheckpoint::StartValidation(policy::ActorCritic net,
                                             const TrainingCounters& counters) {
  CROWDRL_RETURN_IF_ERROR(FinishValidation(/*wait=*/true));
  Running& v = running_;
  if (!v.net) {
    CROWDRL_ASSIGN_OR_RETURN(v.net, policy::MakeNetwork(config_));
  }
  CROWDRL_RETURN_IF_ERROR(policy::DeserializeWeights(policy::SerializeWeights(net), v.net));
  v.counters = counters;
  v.done = false;
  v.thread = std::thread([this] {
    Running& r = running_;
    const SteadyClock::time_point start = SteadyClock::now();
    r.metrics = validator_.Run(r.net);
    r.seconds = SecondsSince(start);
    r.done = true;
  });
  return absl::OkStatus();
}

absl::Status BestCheckpoint::FinishValidation(bool wait) {
  Running& v = running_;
  if (!v.thread.joinable() || (!wait && !v.done)) return absl::OkStatus();
  v.thread.join();
  const env::EvalMetrics& m = v.metrics;
  CROWDRL_RETURN_IF_ERROR(dir_.AppendValidation(
      Validator::CsvRow(v.counters.updates, v.counters.env_steps, m, v.seconds)));
  const ValidationScore score{m.success_rate, m.mean_return};
  const bool improved = !best_validation_.has_value() || BetterValidation(score, *best_validation_);
  std::fprintf(stderr,
               "crowdrl learner: validation at update %lld: SR %.3f, collision %.3f, timeout "
               "%.3f over %d cases (%.1f s)%s\n",
               static_cast<long long>(v.counters.updates), m.success_rate, m.collision_rate,
               m.timeout_rate, m.episodes, v.seconds, improved ? "; the best so far" : "");
  if (!improved) return absl::OkStatus();
  best_validation_ = score;
  return Write(v.net, v.counters, [this, &m](v1::BestCheckpointInfo* info) {
    info->set_selected_by("validation");
    info->set_validation_success_rate(m.success_rate);
    info->set_validation_collision_rate(m.collision_rate);
    info->set_validation_timeout_rate(m.timeout_rate);
    info->set_validation_mean_return(m.mean_return);
    info->set_validation_cases(validator_.cases());
    info->set_validation_first_seed(validator_.first_seed());
  });
}

absl::Status BestCheckpoint::Write(policy::ActorCritic net, const TrainingCounters& counters,
                                   const std::function<void(v1::BestCheckpointInfo*)>& score) {
  // Weights only: what eval and render need.
  CROWDRL_RETURN_IF_ERROR(
      SaveCheckpoint(dir_.best_weights(), config_, counters, net, nullptr, nullptr));
  update_ = counters.updates;
  v1::BestCheckpointInfo info;
  info.set_update(static_cast<int32_t>(counters.updates));
  info.set_env_steps(static_cast<double>(counters.env_steps));
  score(&info);
  return dir_.WriteBestInfo(info);
}

void BestCheckpoint::AddSummaryFields(v1::RunSummary* summary) const {
  summary->set_best_checkpoint_update(static_cast<int32_t>(update_));
  summary->set_best_selected_by(by_validation() ? "validation" : "training_return");
  if (update_ >= 0 && !by_validation()) summary->set_best_mean_return(by_return_.best());
  if (best_validation_.has_value()) {
    summary->set_best_validation_success_rate(best_validation_->success_rate);
  }
}

}  // namespace crowdrl::learner
