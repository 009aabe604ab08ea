// numpy-legacy random numbers (np.random.seed / RandomState, numpy 1.24), bit
// for bit: CrowdNav++ draws every scenario from numpy's global MT19937, so the
// same seed must give the same crowd here. Sources of the semantics: numpy's
// mt19937 legacy seeding (init_genrand), random_standard_uniform (53-bit from
// two 32-bit outputs) and the masked-rejection bounded integers of
// RandomState.randint. See docs/simulator.md, "Random numbers".
#ifndef CROWDRL_ENV_RNG_H_
#define CROWDRL_ENV_RNG_H_

#include <cstdint>
#include <random>

namespace crowdrl::env {

class NumpyRandom {
 public:
  explicit NumpyRandom(uint32_t seed = 0) : engine_(seed) {}

  // np.random.seed(seed) for an integer seed in [0, 2^32).
  void Seed(uint32_t seed) { engine_.seed(seed); }

  // np.random.random(): a double in [0, 1) from two 32-bit outputs.
  double Random() {
    const uint32_t a = static_cast<uint32_t>(engine_()) >> 5;
    const uint32_t b = static_cast<uint32_t>(engine_()) >> 6;
    return (a * 67108864.0 + b) / 9007199254740992.0;
  }

  // np.random.uniform(lo, hi) = lo + (hi - lo) * random().
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Random(); }

  // np.random.randint(lo, hi): an integer in [lo, hi) by masked rejection.
  // Precondition hi > lo. When hi - lo == 1 no draw is consumed (as numpy).
  int64_t RandInt(int64_t lo, int64_t hi);

  // The raw 32-bit MT19937 output (numpy's next_uint32).
  uint32_t NextUint32() { return static_cast<uint32_t>(engine_()); }

 private:
  std::mt19937 engine_;
};

}  // namespace crowdrl::env

#endif  // CROWDRL_ENV_RNG_H_
