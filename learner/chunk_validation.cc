#include "learner/chunk_validation.h"

#include <cmath>
#include <cstring>
#include <vector>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "common/tensor_codec.h"

namespace crowdrl::learner {
namespace {

// Every element 0 or 1 (checked after CheckFloatTensor).
absl::Status CheckFlags(const v1::Tensor& t, const char* name) {
  const char* bytes = t.data().data();
  const size_t n = t.data().size() / sizeof(float);
  for (size_t i = 0; i < n; ++i) {
    float v;
    std::memcpy(&v, bytes + i * sizeof(float), sizeof(float));
    if (v != 0.0f && v != 1.0f) {
      return absl::InvalidArgumentError(
          absl::StrCat(name, ": element ", i, " is ", v, ", expected 0 or 1"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

int64_t MaxChunkBytes(const ChunkSpec& s) {
  const int64_t t = s.steps, k = s.envs;
  const int64_t floats = t * k * s.obs_dim + t * k * 2 + 6 * t * k + k * s.gru_hidden + k +
                         k * s.obs_dim;
  constexpr int64_t kOutcomeBytes = 80;  // 7 fields, generously
  constexpr int64_t kFraming = 4096;     // tags, lengths, shapes, reward sums
  return 4 * floats + t * k * kOutcomeBytes + kFraming;
}

absl::Status ValidateChunkTensors(const v1::TrajectoryChunk& c, const ChunkSpec& s) {
  const int64_t t = s.steps, k = s.envs;
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.observations(), {t, k, s.obs_dim}, "observations"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.starts(), {t, k}, "starts"));
  CROWDRL_RETURN_IF_ERROR(CheckFlags(c.starts(), "starts"));
  CROWDRL_RETURN_IF_ERROR(
      CheckFloatTensor(c.initial_hidden(), {k, s.gru_hidden}, "initial_hidden"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.actions(), {t, k, 2}, "actions"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.log_probs(), {t, k}, "log_probs"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.values(), {t, k}, "values"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.rewards(), {t, k}, "rewards"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.dones(), {t, k}, "dones"));
  CROWDRL_RETURN_IF_ERROR(CheckFlags(c.dones(), "dones"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.bootstrap_value(), {k}, "bootstrap_value"));
  CROWDRL_RETURN_IF_ERROR(
      CheckFloatTensor(c.bootstrap_observation(), {k, s.obs_dim}, "bootstrap_observation"));
  const v1::RewardTermSums& r = c.reward_terms();
  for (double v : {r.goal(), r.collision(), r.timeout(), r.disc(), r.pred(), r.pot(), r.risk()}) {
    if (!std::isfinite(v)) {
      return absl::InvalidArgumentError("reward_terms: a sum is not finite");
    }
  }
  // At most one episode can end per env and step.
  if (c.episodes_size() > t * k) {
    return absl::InvalidArgumentError(absl::StrCat("episodes: ", c.episodes_size(),
                                                   " finished episodes in ", t * k,
                                                   " env steps"));
  }
  for (int i = 0; i < c.episodes_size(); ++i) {
    const v1::EpisodeOutcome& e = c.episodes(i);
    if (e.kind() == v1::EpisodeOutcome::KIND_UNSPECIFIED || e.steps() < 1 ||
        !std::isfinite(e.episode_return()) || !std::isfinite(e.path_length_m()) ||
        !std::isfinite(e.navigation_time_s())) {
      return absl::InvalidArgumentError(
          absl::StrCat("episodes[", i, "]: kind unset, steps < 1 or a value not finite"));
    }
  }
  return absl::OkStatus();
}

}  // namespace crowdrl::learner
