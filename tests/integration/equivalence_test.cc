// Sync mode with one actor reproduces the in-process PPO loop
// (learner/local_trainer.h) on the same seeds: same episode seeds, same
// action samples, same minibatch order, so the same update statistics.
#include <string>
#include <vector>

#include "config/config.h"
#include "gtest/gtest.h"
#include "learner/local_trainer.h"
#include "tests/integration/run_files.h"
#include "tests/test_util.h"

namespace crowdrl::testing {
namespace {

void ExpectRunMatchesInProcessTrainer(const std::vector<std::string>& overrides,
                                      const std::string& name) {
  const std::string dir = MakeTempDir(name);
  std::vector<std::string> args = {"train", "--actors=1", "--skip_eval", "--run_dir=" + dir};
  for (const std::string& o : overrides) {
    args.push_back("--set");
    args.push_back(o);
  }
  const CommandResult r = RunCrowdrl(args, 240);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto curves = ReadCurves(dir);
  ASSERT_EQ(curves.size(), 3u);

  auto config = LoadRunConfig("", overrides);
  ASSERT_TRUE(config.ok()) << config.status();
  auto trainer = learner::LocalTrainer::Create(*config);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  for (size_t i = 0; i < curves.size(); ++i) {
    const learner::PpoStats s = (*trainer)->Iterate();
    const auto& row = curves[i];
    // curves.csv carries 9 significant digits.
    auto near = [](double a, double b) { return std::abs(a - b) <= 1e-6 * (1 + std::abs(b)); };
    EXPECT_PRED2(near, row.at("policy_loss"), s.policy_loss) << "update " << i + 1;
    EXPECT_PRED2(near, row.at("value_loss"), s.value_loss) << "update " << i + 1;
    EXPECT_PRED2(near, row.at("entropy"), s.entropy) << "update " << i + 1;
    EXPECT_PRED2(near, row.at("approx_kl"), s.approx_kl) << "update " << i + 1;
    EXPECT_PRED2(near, row.at("clip_fraction"), s.clip_fraction) << "update " << i + 1;
    EXPECT_PRED2(near, row.at("grad_norm"), s.grad_norm) << "update " << i + 1;
    EXPECT_PRED2(near, row.at("explained_variance"), s.explained_variance) << "update " << i + 1;
    EXPECT_EQ(row.at("env_steps"), (*trainer)->counters().env_steps);
  }
}

TEST(EquivalenceTest, SyncOneActorMatchesInProcessTrainer) {
  ExpectRunMatchesInProcessTrainer(
      {"env.human_num=5", "ppo.epochs=2", "ppo.total_env_steps=1440", "seed=7"}, "equivalence");
}

// Two update threads in both: the same split gives the same sums, run after
// run. Before policy/blas_guard.h this failed in 4 of 5 runs (concurrent
// calls into Debian's serial OpenBLAS gave wrong products now and then).
TEST(EquivalenceTest, TwoUpdateThreadsAreReproducibleRunToRun) {
  ExpectRunMatchesInProcessTrainer({"env.human_num=5", "ppo.epochs=2", "ppo.total_env_steps=1440",
                                    "seed=7", "ppo.update_threads=2"},
                                   "equivalence_two_threads");
}

}  // namespace
}  // namespace crowdrl::testing
