#include "learner/chunk_validation.h"

#include <cmath>
#include <cstring>
#include <vector>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "common/tensor_codec.h"

namespace crowdrl::learner {
namespace {

// Every element in [lo, hi] (checked after CheckFloatTensor, so finite).
absl::Status CheckRange(const v1::Tensor& t, float lo, float hi, const char* name) {
  const char* bytes = t.data().data();
  const size_t n = t.data().size() / sizeof(float);
  for (size_t i = 0; i < n; ++i) {
    float v;
    std::memcpy(&v, bytes + i * sizeof(float), sizeof(float));
    if (v < lo || v > hi) {
      return absl::InvalidArgumentError(absl::StrCat(name, ": element ", i, " is ", v,
                                                     ", outside [", lo, ", ", hi, "]"));
    }
  }
  return absl::OkStatus();
}

// Finite and |v| <= bound.
bool Bounded(double v, double bound) { return std::isfinite(v) && std::abs(v) <= bound; }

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
  const ChunkBounds b;
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.observations(), {t, k, s.obs_dim}, "observations"));
  CROWDRL_RETURN_IF_ERROR(
      CheckRange(c.observations(), -b.observation, b.observation, "observations"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.starts(), {t, k}, "starts"));
  CROWDRL_RETURN_IF_ERROR(CheckFlags(c.starts(), "starts"));
  CROWDRL_RETURN_IF_ERROR(
      CheckFloatTensor(c.initial_hidden(), {k, s.gru_hidden}, "initial_hidden"));
  CROWDRL_RETURN_IF_ERROR(CheckRange(c.initial_hidden(), -b.hidden, b.hidden, "initial_hidden"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.actions(), {t, k, 2}, "actions"));
  CROWDRL_RETURN_IF_ERROR(CheckRange(c.actions(), -b.action, b.action, "actions"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.log_probs(), {t, k}, "log_probs"));
  CROWDRL_RETURN_IF_ERROR(CheckRange(c.log_probs(), -b.log_prob, b.log_prob, "log_probs"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.values(), {t, k}, "values"));
  CROWDRL_RETURN_IF_ERROR(CheckRange(c.values(), -b.value, b.value, "values"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.rewards(), {t, k}, "rewards"));
  CROWDRL_RETURN_IF_ERROR(CheckRange(c.rewards(), -b.reward, b.reward, "rewards"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.dones(), {t, k}, "dones"));
  CROWDRL_RETURN_IF_ERROR(CheckFlags(c.dones(), "dones"));
  CROWDRL_RETURN_IF_ERROR(CheckFloatTensor(c.bootstrap_value(), {k}, "bootstrap_value"));
  CROWDRL_RETURN_IF_ERROR(CheckRange(c.bootstrap_value(), -b.value, b.value, "bootstrap_value"));
  CROWDRL_RETURN_IF_ERROR(
      CheckFloatTensor(c.bootstrap_observation(), {k, s.obs_dim}, "bootstrap_observation"));
  CROWDRL_RETURN_IF_ERROR(CheckRange(c.bootstrap_observation(), -b.observation, b.observation,
                                     "bootstrap_observation"));
  // Sums over the chunk's t * k steps of per-step terms within b.reward.
  const double sum_bound = static_cast<double>(t * k) * b.reward;
  const v1::RewardTermSums& r = c.reward_terms();
  for (double v : {r.goal(), r.collision(), r.timeout(), r.disc(), r.pred(), r.pot(), r.risk()}) {
    if (!Bounded(v, sum_bound)) {
      return absl::InvalidArgumentError(
          absl::StrCat("reward_terms: a sum is ", v, ", not finite or beyond +-", sum_bound));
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
    // proto3 keeps enum values it does not know: range-check before any use.
    if (!v1::EpisodeOutcome::Kind_IsValid(e.kind()) ||
        e.kind() == v1::EpisodeOutcome::KIND_UNSPECIFIED) {
      return absl::InvalidArgumentError(absl::StrCat(
          "episodes[", i, "]: kind ", static_cast<int>(e.kind()), " is not a known outcome"));
    }
    if (e.steps() < 1 || e.steps() > b.episode_steps || e.intrusion_steps() < 0 ||
        e.intrusion_steps() > e.steps()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "episodes[", i, "]: steps ", e.steps(), " (must be in [1, ", b.episode_steps,
          "]) or intrusion_steps ", e.intrusion_steps(), " (must be in [0, steps])"));
    }
    const double steps = static_cast<double>(e.steps());
    if (!Bounded(e.episode_return(), steps * b.reward) ||
        !Bounded(e.path_length_m(), steps * b.step_length_m) || e.path_length_m() < 0 ||
        !Bounded(e.navigation_time_s(), steps * b.step_seconds) || e.navigation_time_s() < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "episodes[", i,
          "]: return, path length or navigation time not finite, negative (length, time) or "
          "beyond what ", e.steps(), " steps can give"));
    }
  }
  return absl::OkStatus();
}

}  // namespace crowdrl::learner
