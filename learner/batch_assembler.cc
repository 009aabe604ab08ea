#include "learner/batch_assembler.h"

#include <algorithm>
#include <utility>

#include "policy/chunk_codec.h"

namespace crowdrl::learner {

BatchAssembler::BatchAssembler(const v1::RunConfig& config, ScaleRewards scale,
                               StreamingLeases streaming)
    : sync_(config.distributed().mode() == v1::DistributedConfig::SYNC),
      wanted_(config.ppo().num_envs()),
      max_policy_lag_(config.distributed().max_policy_lag()),
      scale_(std::move(scale)),
      streaming_(std::move(streaming)) {}

BatchAssembler::Decision BatchAssembler::Add(const v1::TrajectoryChunk& chunk,
                                             int64_t current_version) {
  Decision d;
  const int64_t lag = current_version - chunk.policy_version();
  const int64_t envs = chunk.actions().shape(1);
  // Sync: a chunk that would overfill the batch gives its first envs, so a
  // batch always completes once enough envs arrived, whatever K each actor
  // (or a stranger) runs; the rest of that chunk is dropped.
  int64_t take = envs;
  if (sync_) {
    if (lag > 0) {
      d.drop_reason = ChunkRefusal::kStaleVersion;
      return d;
    }
    take = std::min(envs, wanted_ - envs_);
    if (take <= 0) {
      d.drop_reason = ChunkRefusal::kSurplus;
      return d;
    }
  } else if (lag > max_policy_lag_) {
    d.drop_reason = ChunkRefusal::kStaleVersion;
    return d;
  }
  Part part;
  part.slot = chunk.actor_slot();
  part.lag = lag;
  part.batch = policy::DecodeChunk(chunk);
  if (scale_) scale_(&part.batch, chunk.lease_id());
  if (take < envs) {
    part.batch = policy::FirstEnvs(part.batch, take);
    partial_chunks_ += 1;
  }
  part.episodes.assign(chunk.episodes().begin(), chunk.episodes().end());
  parts_.push_back(std::move(part));
  envs_ += take;
  d.used = true;
  d.envs_taken = take;
  // Sync: if the other live actors cannot fill the batch, ask this one for
  // another chunk with the same weights (fewer actors x K than ppo.num_envs).
  if (sync_ && envs_ < wanted_) {
    delivered_.insert(chunk.lease_id());
    int64_t expected = 0;
    if (streaming_) {
      for (const auto& [lease, k] : streaming_()) {
        if (delivered_.count(lease) == 0) expected += k;
      }
    }
    d.send_more = envs_ + expected < wanted_;
  }
  return d;
}

BatchAssembler::Batch BatchAssembler::Take() {
  if (sync_) {
    // Arrival order depends on timing; slot order does not.
    std::stable_sort(parts_.begin(), parts_.end(),
                     [](const Part& a, const Part& b) { return a.slot < b.slot; });
  }
  Batch out;
  std::vector<policy::RolloutBatch> batches;
  double lag_sum = 0.0;
  for (Part& p : parts_) {
    batches.push_back(std::move(p.batch));
    out.episodes.insert(out.episodes.end(), p.episodes.begin(), p.episodes.end());
    out.lags.push_back(p.lag);
    lag_sum += static_cast<double>(p.lag);
  }
  out.chunks = static_cast<int>(parts_.size());
  out.mean_lag = lag_sum / std::max(1, out.chunks);
  out.rollout = policy::ConcatEnvs(batches);
  parts_.clear();
  delivered_.clear();
  envs_ = 0;
  return out;
}

}  // namespace crowdrl::learner
