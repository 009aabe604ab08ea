// Episode seeds. A seed is the value passed to np.random.seed at reset.
// CrowdNav++ offsets: validation 0 + 425 + k, test 1000 + 425 + k, training
// 2000 + 425 + rank + nenv * j. Training seeds here always start at
// kTrainSeedBase so that they never touch the validation or test cases.
#ifndef CROWDRL_ENV_SEEDS_H_
#define CROWDRL_ENV_SEEDS_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace crowdrl::env {

inline constexpr uint32_t kTestSeedBase = 1425;   // 1000 + 425
inline constexpr uint32_t kTrainSeedBase = 2425;  // 2000 + 425
inline constexpr int kMaxTestCases = 1000;

// Seed of training episode `episode` of env `env_index` out of `num_envs`
// parallel envs. Run seed 0 gives CrowdNav++'s 2425 + rank + nenv * j; other
// run seeds shift the sequence. Always >= kTrainSeedBase (wraps below 2^32).
inline uint32_t TrainingSeed(int env_index, int num_envs, int64_t episode,
                             uint32_t run_seed = 0) {
  constexpr uint64_t kSpan = (uint64_t{1} << 32) - kTrainSeedBase;
  const uint64_t offset = static_cast<uint64_t>(run_seed) * 1000003ULL +
                          static_cast<uint64_t>(env_index) +
                          static_cast<uint64_t>(num_envs) * static_cast<uint64_t>(episode);
  return static_cast<uint32_t>(kTrainSeedBase + offset % kSpan);
}

// Seeds of the distributed actors. A lease's seed stream s (0, 1, 2, ... in
// the order the learner grants leases, never reused within a run) owns the
// env-episode grid
//   seed = 2425 + (run_seed * 1000003 + (episode * kSeedStreams + s) * kMaxEnvsPerActor + env)
//          mod (2^32 - 2425),
// so no two (stream, env, episode) share a seed while stream < kSeedStreams,
// env < kMaxEnvsPerActor and episode < 2^32 / (kSeedStreams * kMaxEnvsPerActor)
// = 65536 episodes per env; beyond that the sequence wraps (the learner warns
// when it grants stream kSeedStreams). Never a validation or test seed.
inline constexpr int kMaxEnvsPerActor = 64;
inline constexpr uint32_t kSeedStreams = 1024;
inline uint32_t ActorSeed(uint32_t run_seed, uint32_t stream, int env_index, int64_t episode) {
  constexpr uint64_t kSpan = (uint64_t{1} << 32) - kTrainSeedBase;
  const uint64_t cell =
      (static_cast<uint64_t>(episode) * kSeedStreams + stream % kSeedStreams) *
          kMaxEnvsPerActor +
      static_cast<uint64_t>(env_index);
  const uint64_t offset = static_cast<uint64_t>(run_seed) * 1000003ULL + cell;
  return static_cast<uint32_t>(kTrainSeedBase + offset % kSpan);
}

// CrowdNav++'s validation case 0 (0 + 425): a held-out set for choosing
// settings that never touches the test cases (eval.first_seed).
inline constexpr uint32_t kValidationSeedBase = 425;

// The seeds of an evaluation of `cases` episodes, from case 0's seed
// `first_seed` (kTestSeedBase: the test cases):
//   "crowdrl":  first_seed + k for k = 0..cases-1 (distinct cases);
//   "crowdnav": CrowdNav++'s loop, which resets twice per episode: cases
//               0, 2, 4, ... each run twice (500 episodes = 250 cases).
absl::StatusOr<std::vector<uint32_t>> EvaluationSeeds(absl::string_view protocol,
                                                      int cases,
                                                      uint32_t first_seed = kTestSeedBase);

}  // namespace crowdrl::env

#endif  // CROWDRL_ENV_SEEDS_H_
