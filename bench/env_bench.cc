// Google Benchmark for the simulator hot paths: one ORCA query and one env
// step at 10/20/30 humans with each predictor. Run:
//   build/bench/env_bench --benchmark_min_time=1
#include <vector>

#include "benchmark/benchmark.h"
#include "env/crowd_env.h"
#include "env/orca.h"
#include "env/robot_policy.h"
#include "env/seeds.h"

namespace crowdrl::env {
namespace {

void BM_OrcaQuery(benchmark::State& state) {
  // The ego of a 20-human crowd from a real reset.
  EnvParams p;
  CrowdEnv env(p, RewardParams{});
  env.Reset(kTestSeedBase);
  for (int i = 0; i < 10 && !env.done(); ++i) env.Step({0.0, 0.0});
  std::vector<OrcaNeighbor> others;
  for (int i = 1; i < p.human_num; ++i) {
    const AgentState& h = env.humans()[i];
    others.push_back({{static_cast<float>(h.position.x()), static_cast<float>(h.position.y())},
                      {static_cast<float>(h.velocity.x()), static_cast<float>(h.velocity.y())},
                      env.OrcaRadius(h.radius)});
  }
  const AgentState& ego = env.humans()[0];
  OrcaQuery q;
  q.position = {static_cast<float>(ego.position.x()), static_cast<float>(ego.position.y())};
  q.velocity = {static_cast<float>(ego.velocity.x()), static_cast<float>(ego.velocity.y())};
  q.pref_velocity = {1.0f, 0.0f};
  q.radius = env.OrcaRadius(ego.radius);
  q.max_speed = static_cast<float>(ego.v_pref);
  q.neighbor_dist = 10.0f;
  q.time_horizon = 5.0f;
  q.time_step = 0.25f;
  OrcaSolver solver;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        solver.ComputeVelocity(q, others.data(), static_cast<int>(others.size())));
  }
}
BENCHMARK(BM_OrcaQuery);

void BM_EnvStep(benchmark::State& state) {
  EnvParams p;
  p.human_num = static_cast<int>(state.range(0));
  p.predictor = static_cast<Predictor>(state.range(1));
  CrowdEnv env(p, RewardParams{});
  GoalPolicy policy;
  int64_t episode = 0;
  env.Reset(TrainingSeed(0, 1, episode));
  for (auto _ : state) {
    if (env.done()) env.Reset(TrainingSeed(0, 1, ++episode));
    benchmark::DoNotOptimize(env.Step(policy.Act(env)));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EnvStep)
    ->ArgNames({"humans", "predictor"})
    ->ArgsProduct({{10, 20, 30},
                   {static_cast<int>(Predictor::kNone),
                    static_cast<int>(Predictor::kConstVel),
                    static_cast<int>(Predictor::kTruth)}});

}  // namespace
}  // namespace crowdrl::env

BENCHMARK_MAIN();
