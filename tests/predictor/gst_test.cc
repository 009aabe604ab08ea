// Tests for predictor/: the GST model's shapes, masking and determinism, its
// file format, the windows of recorded trajectories, training (it learns,
// and a resumed run continues to the same numbers) and the env adapter.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "config/env_params.h"
#include "env/crowd_env.h"
#include "env/env_batch.h"
#include "env/robot_policy.h"
#include "gtest/gtest.h"
#include "predictor/gst_inference.h"
#include "predictor/gst_model.h"
#include "predictor/gst_predictor.h"
#include "predictor/trajectories.h"
#include "predictor/training.h"
#include "tests/test_util.h"

namespace crowdrl::predictor {
namespace {

GstDims SmallDims() {
  GstDims d;
  d.history = 4;
  d.horizon = 3;
  d.embed = 16;
  d.node_heads = 2;
  d.edge_heads = 2;
  d.edge_hidden = 8;
  d.feedforward = 16;
  d.lstm_hidden = 16;
  return d;
}

// B windows of H humans on straight lines; human 0 of sample 0 unseen at
// the newest frame, human 1 never seen.
GstInput LineInput(int64_t b, int64_t t, int64_t h) {
  torch::manual_seed(7);
  GstInput in;
  const torch::Tensor start = torch::rand({b, 1, h, 2}) * 10.0 - 5.0;
  const torch::Tensor velocity = torch::rand({b, 1, h, 2}) - 0.5;
  const torch::Tensor steps = torch::arange(t, torch::kFloat).view({1, t, 1, 1});
  in.positions = start + steps * velocity * 0.25;
  in.valid = torch::ones({b, t, h});
  in.valid.index_put_({0, t - 1, 0}, 0.0);
  in.valid.index_put_({torch::indexing::Slice(), torch::indexing::Slice(), 1}, 0.0);
  return in;
}

TEST(GstModelTest, ShapesAndMasks) {
  const GstDims dims = SmallDims();
  torch::manual_seed(1);
  GstNet net(dims);
  const GstInput in = LineInput(3, dims.history, 5);
  const GstOutput out = net->forward(in, 0.5, /*hard=*/false);
  EXPECT_EQ(out.mu.sizes(), (std::vector<int64_t>{3, dims.horizon, 5, 2}));
  EXPECT_EQ(out.sigma.sizes(), out.mu.sizes());
  EXPECT_EQ(out.rho.sizes(), (std::vector<int64_t>{3, dims.horizon, 5}));
  EXPECT_EQ(out.positions.sizes(), out.mu.sizes());
  EXPECT_TRUE((out.sigma > 0).all().item<bool>());
  EXPECT_TRUE((out.rho.abs() < 1).all().item<bool>());
  EXPECT_EQ(out.present[0][0].item<float>(), 0.0f);
  EXPECT_EQ(out.present[1][0].item<float>(), 1.0f);
  // An unseen human is not moved: its "prediction" is 0 displacement.
  EXPECT_EQ(out.mu[0].select(1, 0).abs().sum().item<float>(), 0.0f);
}

TEST(GstModelTest, UnseenHumansDoNotChangeThePredictionsOfOthers) {
  const GstDims dims = SmallDims();
  torch::manual_seed(1);
  GstNet net(dims);
  GstInput in = LineInput(2, dims.history, 6);
  const torch::Tensor before = net->forward(in, 1.0, /*hard=*/true).positions;
  // Human 1 is never seen: move it anywhere.
  in.positions.index_put_({torch::indexing::Slice(), torch::indexing::Slice(), 1},
                          torch::full({2, dims.history, 2}, 123.0));
  const torch::Tensor after = net->forward(in, 1.0, /*hard=*/true).positions;
  for (int i : {0, 2, 3, 4, 5}) {
    EXPECT_TRUE(torch::allclose(before.select(2, i), after.select(2, i), 1e-5, 1e-6)) << i;
  }
}

TEST(GstModelTest, PredictionsMoveWithTheCrowd) {
  // Displacements and relative positions only: shifting everyone shifts
  // the predictions by the same amount.
  const GstDims dims = SmallDims();
  torch::manual_seed(2);
  GstNet net(dims);
  GstInput in = LineInput(2, dims.history, 5);
  const torch::Tensor before = net->forward(in, 1.0, true).positions;
  in.positions = in.positions + torch::tensor({3.0f, -2.0f});
  const torch::Tensor after = net->forward(in, 1.0, true).positions;
  const torch::Tensor present = in.valid.select(1, dims.history - 1).unsqueeze(1).unsqueeze(-1);
  EXPECT_TRUE(torch::allclose((after - before) * present,
                              torch::tensor({3.0f, -2.0f}) * present, 1e-4, 1e-4));
}

TEST(GstModelTest, InferenceIsDeterministicAndTrainingSamplesAreSeeded) {
  const GstDims dims = SmallDims();
  torch::manual_seed(3);
  GstNet a(dims);
  torch::manual_seed(3);
  GstNet b(dims);
  const GstInput in = LineInput(2, dims.history, 5);
  EXPECT_TRUE(torch::equal(a->forward(in, 1.0, true).positions, b->forward(in, 1.0, true).positions));
  EXPECT_TRUE(torch::equal(a->forward(in, 1.0, true).positions, a->forward(in, 1.0, true).positions));
  torch::manual_seed(9);
  const torch::Tensor soft1 = a->forward(in, 0.5, false).positions;
  torch::manual_seed(9);
  const torch::Tensor soft2 = a->forward(in, 0.5, false).positions;
  EXPECT_TRUE(torch::equal(soft1, soft2));
}

TEST(GstModelTest, InferenceOverThePickedKeysEqualsTheMaskedSoftmax) {
  const GstDims dims = SmallDims();
  torch::manual_seed(4);
  GstNet net(dims);
  const GstInput in = LineInput(3, dims.history, 7);
  const torch::Tensor picked = net->forward(in, 1.0, true).positions;
  net->set_dense_inference(true);
  const torch::Tensor dense = net->forward(in, 1.0, true).positions;
  EXPECT_TRUE(torch::allclose(picked, dense, 1e-5, 1e-5))
      << (picked - dense).abs().max().item<float>();
}

TEST(GstModelTest, SeparableLayerNormEqualsLayerNormOfThePairSums) {
  torch::manual_seed(6);
  const torch::Tensor a = torch::randn({2, 3, 5, 8}) * 3.0 + 1.0;
  const torch::Tensor b = torch::randn({2, 3, 4, 8});
  const torch::Tensor weight = torch::randn({8}), bias = torch::randn({8});
  const torch::Tensor expected =
      torch::layer_norm(a.unsqueeze(-2) + b.unsqueeze(-3), {8}, weight, bias, 1e-5);
  const torch::Tensor got = SeparableLayerNorm(a, b, weight, bias);
  ASSERT_EQ(got.sizes(), expected.sizes());
  EXPECT_TRUE(torch::allclose(got, expected, 1e-4, 1e-4))
      << (got - expected).abs().max().item<float>();
}

TEST(GstModelTest, NllIsTheBivariateGaussianDensity) {
  GstOutput out;
  out.mu = torch::tensor({0.1f, -0.2f}).view({1, 1, 1, 2});
  out.sigma = torch::tensor({0.5f, 0.25f}).view({1, 1, 1, 2});
  out.rho = torch::tensor({0.3f}).view({1, 1, 1});
  out.present = torch::ones({1, 1});
  const torch::Tensor target = torch::tensor({0.4f, 0.1f}).view({1, 1, 1, 2});
  // By hand: nx = 0.6, ny = 1.2, z = 0.36 - 2*0.3*0.72 + 1.44 = 1.368,
  // nll = log 0.5 + log 0.25 + 0.5 log 0.91 + 1.368 / 1.82.
  const double expected =
      std::log(0.5) + std::log(0.25) + 0.5 * std::log(0.91) + 1.368 / 1.82;
  EXPECT_NEAR(GaussianNll(out, target, torch::ones({1, 1, 1})).item<double>(), expected, 1e-5);
  EXPECT_EQ(GaussianNll(out, target, torch::zeros({1, 1, 1})).item<double>(), 0.0);
}

std::vector<float> Values(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

TrajectoryData Recorded(int episodes, int humans, uint32_t seed, bool predictions = false) {
  CollectOptions o;
  o.env.human_num = humans;
  o.env.predict_steps = 3;
  o.first_seed = seed;
  o.episodes = episodes;
  o.record_predictions = predictions;
  absl::StatusOr<TrajectoryData> data = CollectTrajectories(o);
  EXPECT_TRUE(data.ok()) << data.status();
  return *std::move(data);
}

TEST(TrajectoriesTest, CollectionIsDeterministicAndMatchesTheEnvsHistory) {
  const TrajectoryData a = Recorded(3, 6, 77), b = Recorded(3, 6, 77);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.visible, b.visible);
  EXPECT_EQ(a.tracks, b.tracks);
  EXPECT_EQ(a.episode_starts, b.episode_starts);
  ASSERT_EQ(a.episodes(), 3);
  // Replaying episode 0 with the same robot gives the same frames the
  // env's own history shows.
  env::EnvParams p;
  p.human_num = 6;
  p.predictor = env::Predictor::kNone;
  env::CrowdEnv env(p, env::RewardParams{});
  auto robot = env::MakeRobotPolicy("orca");
  ASSERT_TRUE(robot.ok());
  env.Reset(77);
  (*robot)->Reset(env);
  for (int64_t f = 0; f < a.EpisodeEnd(0); ++f) {
    const int t = env.history_steps();
    for (int i = 0; i < 6; ++i) {
      ASSERT_EQ(a.positions[2 * (f * 6 + i)], env.history_positions()[2 * ((t - 1) * 6 + i)]);
      ASSERT_EQ(a.visible[f * 6 + i], env.history_valid()[(t - 1) * 6 + i]);
    }
    if (!env.done()) env.Step((*robot)->Act(env));
  }
}

TEST(TrajectoriesTest, WindowsFollowTracksEpisodesAndVisibility) {
  // One hand-made episode of 2 humans over 6 frames; human 1 respawns
  // between frames 2 and 3 and is unseen at frame 1.
  TrajectoryData d;
  d.humans = 2;
  for (int f = 0; f < 6; ++f) {
    d.positions.insert(d.positions.end(), {1.0f * f, 0.0f, 10.0f, 1.0f * f});
    d.visible.insert(d.visible.end(), {1, static_cast<uint8_t>(f == 1 ? 0 : 1)});
    d.tracks.insert(d.tracks.end(), {0, f < 3 ? 0 : 1});
  }
  d.episode_starts = {0};
  const Windows w = MakeWindows(d, {2, 4}, /*history=*/3, /*horizon=*/2);
  ASSERT_EQ(w.valid.size(2), 2);
  // Window at frame 2: frames 0, 1, 2; human 1 unseen at 1.
  EXPECT_EQ(Values(w.valid[0].select(1, 0)), (std::vector<float>{1.0f, 1.0f, 1.0f}));
  EXPECT_EQ(Values(w.valid[0].select(1, 1)), (std::vector<float>{1.0f, 0.0f, 1.0f}));
  // Its targets: human 0 moves +1 in x per frame; human 1's track ends.
  EXPECT_FLOAT_EQ(w.target[0][0][0][0].item<float>(), 1.0f);
  EXPECT_EQ(w.target_mask[0].select(1, 1).sum().item<float>(), 0.0f);
  EXPECT_EQ(w.target_mask[0].select(1, 0).sum().item<float>(), 2.0f);
  // Window at frame 4: human 1's history starts at its new track (frame 3).
  EXPECT_EQ(Values(w.valid[1].select(1, 1)), (std::vector<float>{0.0f, 1.0f, 1.0f}));
  // Frame 4 has one step left in the episode.
  EXPECT_EQ(Values(w.target_mask[1].select(1, 0)), (std::vector<float>{1.0f, 0.0f}));
  EXPECT_FLOAT_EQ(w.future[1][0][0][0].item<float>(), 5.0f);
}

TEST(TrajectoriesTest, FilesRoundTripAndForeignFilesAreRefused) {
  const std::string dir = testing::MakeTempDir("trajectories");
  const TrajectoryData a = Recorded(2, 4, 5, /*predictions=*/true);
  ASSERT_TRUE(SaveTrajectories(dir + "/t.traj", a).ok());
  absl::StatusOr<TrajectoryData> b = LoadTrajectories(dir + "/t.traj");
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ(b->positions, a.positions);
  EXPECT_EQ(b->truth, a.truth);
  EXPECT_EQ(b->origin, a.origin);
  EXPECT_EQ(LoadTrajectories(dir + "/none").status().code(), absl::StatusCode::kNotFound);
  std::ofstream(dir + "/junk") << "not an archive";
  EXPECT_EQ(LoadTrajectories(dir + "/junk").status().code(), absl::StatusCode::kDataLoss);
}

TEST(GstFileTest, SavedModelsPredictTheSameAndForeignFilesAreRefused) {
  const std::string dir = testing::MakeTempDir("gst_file");
  torch::manual_seed(4);
  GstNet net(SmallDims());
  GstModelInfo info;
  info.dims = SmallDims();
  info.origin = "test";
  ASSERT_TRUE(SaveGstModel(dir + "/m.pt", net, info).ok());
  auto loaded = LoadGstModel(dir + "/m.pt");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->second.dims.horizon, 3);
  EXPECT_EQ(loaded->second.origin, "test");
  const GstInput in = LineInput(2, 4, 5);
  EXPECT_TRUE(torch::equal(net->forward(in, 1.0, true).positions,
                           loaded->first->forward(in, 1.0, true).positions));

  EXPECT_EQ(LoadGstModel(dir + "/missing.pt").status().code(), absl::StatusCode::kNotFound);
  std::ofstream(dir + "/junk.pt") << "junk";
  EXPECT_EQ(LoadGstModel(dir + "/junk.pt").status().code(), absl::StatusCode::kDataLoss);
  // A LibTorch archive that is not a predictor (a trajectory file here).
  ASSERT_TRUE(SaveTrajectories(dir + "/t.traj", Recorded(1, 3, 1)).ok());
  const absl::Status foreign = LoadGstModel(dir + "/t.traj").status();
  EXPECT_EQ(foreign.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(foreign.message().find("not a crowdrl trajectory-predictor model"), std::string::npos);

  // Through env's registry: a model for another horizon is refused for the
  // env's predict_steps, naming both.
  RegisterGstPredictorLoader();
  env::EnvParams p;
  p.predictor = env::Predictor::kGst;
  p.predictor_model = dir + "/m.pt";
  p.predict_steps = 5;
  const absl::Status horizon = env::PredictorFor(p).status();
  EXPECT_NE(horizon.message().find("predicts 3 steps, env.predict_steps is 5"), std::string::npos)
      << horizon;
  p.predict_steps = 3;
  EXPECT_TRUE(env::PredictorFor(p).ok());
}

TEST(GstPredictorTest, BatchedEnvsAgreeWithOneEnvAtATime) {
  const std::string dir = testing::MakeTempDir("gst_env");
  torch::manual_seed(5);
  GstNet net(SmallDims());
  GstModelInfo info;
  info.dims = SmallDims();
  ASSERT_TRUE(SaveGstModel(dir + "/m.pt", net, info).ok());
  RegisterGstPredictorLoader();
  env::EnvParams p;
  p.human_num = 8;
  p.predictor = env::Predictor::kGst;
  p.predictor_model = dir + "/m.pt";
  p.predict_steps = 3;
  env::EnvBatch batch(3, p, env::RewardParams{});
  std::vector<env::CrowdEnv> alone(3, env::CrowdEnv(p, env::RewardParams{}));
  batch.Reset();
  for (int i = 0; i < 3; ++i) alone[i].Reset(batch.env(i).seed());
  const int obs = env::CrowdEnv::ObservationSize(p);
  double worst = 0.0;
  for (int step = 0; step < 60; ++step) {
    const std::vector<double> actions = {0.5, 0.2, -0.3, 0.7, 0.0, -0.6};
    batch.Step(actions.data());
    for (int i = 0; i < 3; ++i) {
      if (alone[i].Step({actions[2 * i], actions[2 * i + 1]}).done) {
        alone[i].Reset(batch.env(i).seed());
      }
      for (int j = 0; j < obs; ++j) {
        worst = std::max(worst, static_cast<double>(std::fabs(
                                    alone[i].observation()[j] - batch.observations()[i * obs + j])));
      }
    }
  }
  // The same model on the same histories; only the GEMM's batch differs.
  EXPECT_LT(worst, 1e-4);
}

// GstInference against the module's inference forward on the same input:
// the largest |difference| of the predicted positions (m), and how many
// (sample, human) predictions differ by more than 1e-4 m.
struct Agreement {
  float worst = 0.0f;
  int64_t differing = 0;
  int64_t predictions = 0;
};
Agreement Compare(GstNet& net, const GstInput& in) {
  const int64_t b = in.positions.size(0), t = in.positions.size(1), w = in.positions.size(2);
  const int64_t k = net->dims().horizon;
  torch::Tensor reference;
  {
    c10::InferenceMode inference;
    reference = net->forward(in, 1.0, /*hard=*/true).positions.contiguous();
  }
  const GstInference fused(*net);
  const std::vector<float> positions = Values(in.positions);
  const torch::Tensor valid_bytes = (in.valid > 0.5).to(torch::kUInt8).contiguous();
  const std::vector<uint8_t> valid(valid_bytes.data_ptr<uint8_t>(),
                                   valid_bytes.data_ptr<uint8_t>() + valid_bytes.numel());
  std::vector<float> out(b * k * w * 2, -1.0f);
  fused.Predict(static_cast<int>(b), static_cast<int>(w), positions.data(), valid.data(),
                out.data());
  const torch::Tensor diff =
      (torch::from_blob(out.data(), {b, k, w, 2}) - reference).abs().amax({1, 3});  // [B, W]
  Agreement a;
  a.worst = diff.max().item<float>();
  a.differing = (diff > 1e-4).sum().item<int64_t>();
  a.predictions = (in.valid.select(1, t - 1) > 0.5).sum().item<int64_t>();
  return a;
}

TEST(GstInferenceTest, EqualsTheModulesInferenceForward) {
  const GstDims dims = SmallDims();
  torch::manual_seed(12);
  GstNet net(dims);
  // Lines with an unseen newest frame and a column never seen.
  const Agreement lines = Compare(net, LineInput(3, dims.history, 7));
  EXPECT_LT(lines.worst, 1e-4);
  // Holes anywhere: a third of the cells unseen (first frames, middles,
  // the newest), whole frames of one sample empty.
  GstInput holes = LineInput(4, dims.history, 9);
  holes.valid = (torch::rand({4, dims.history, 9}) > 0.33).to(torch::kFloat);
  holes.valid.index_put_({1, 1}, 0.0);
  const Agreement random = Compare(net, holes);
  EXPECT_LT(random.worst, 1e-4);
  EXPECT_GT(random.predictions, 15);
  // Recorded crowds (ORCA robot, 10 humans), 16 windows as one batch.
  const TrajectoryData data = Recorded(2, 10, 77);
  const std::vector<int64_t> frames = WindowFrames(data, 0, data.episodes());
  ASSERT_GE(frames.size(), 16u);
  const Windows w = MakeWindows(
      data, std::vector<int64_t>(frames.begin(), frames.begin() + 16), dims.history,
      dims.horizon);
  const Agreement recorded = Compare(net, {w.positions, w.valid});
  EXPECT_LT(recorded.worst, 1e-4);
  // Nothing seen, or nothing seen at the newest frame: all zeros, as the module.
  GstInput none = LineInput(2, dims.history, 3);
  none.valid.zero_();
  EXPECT_EQ(Compare(net, none).worst, 0.0f);
  GstInput gone = LineInput(2, dims.history, 3);
  gone.valid.select(1, dims.history - 1).zero_();
  EXPECT_EQ(Compare(net, gone).worst, 0.0f);
}

TEST(GstInferenceTest, TheShippedModelAgreesOnTwentyHumanCrowds) {
  auto loaded = LoadGstModel(testing::SourcePath("models/predictor/gst.pt"));
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  GstNet& net = loaded->first;
  const GstDims& dims = net->dims();
  const TrajectoryData data = Recorded(3, 20, 4100);
  const std::vector<int64_t> frames = WindowFrames(data, 0, data.episodes());
  int64_t differing = 0, predictions = 0;
  float worst = 0.0f;
  for (size_t at = 0; at + 8 <= frames.size() && at < 400; at += 8) {
    const Windows w = MakeWindows(
        data, std::vector<int64_t>(frames.begin() + at, frames.begin() + at + 8), dims.history,
        dims.horizon);
    const Agreement a = Compare(net, {w.positions, w.valid});
    differing += a.differing;
    predictions += a.predictions;
    worst = std::max(worst, a.worst);
  }
  ASSERT_GT(predictions, 1000);
  // Float rounding could flip an arg max between two near-equal edge
  // logits, changing one human's prediction (measured here: none of 1,370
  // differs by more than 1e-4 m; the largest difference 1e-6 m).
  EXPECT_LE(differing, predictions / 200) << "worst " << worst;
}

TEST(GstTrainingTest, LearnsOnATinyDataSetAndResumesToTheSameNumbers) {
  const std::string dir = testing::MakeTempDir("gst_train");
  ASSERT_TRUE(SaveTrajectories(dir + "/train.traj", Recorded(24, 8, 100)).ok());
  TrainOptions o;
  o.data = dir + "/train.traj";
  o.dims = SmallDims();
  o.steps = 300;
  o.eval_every = 100;
  o.batch = 16;
  o.validation_fraction = 0.25;
  o.out = dir + "/straight";
  absl::StatusOr<TrainResult> straight = TrainGst(o);
  ASSERT_TRUE(straight.ok()) << straight.status();

  // Held-out episodes (other seeds): trained beats untrained by far.
  const TrajectoryData held_out = Recorded(6, 8, 900);
  torch::manual_seed(o.seed);
  GstNet untrained(o.dims);
  auto trained = LoadGstModel(straight->model_path);
  ASSERT_TRUE(trained.ok());
  const double before = EvaluateGst(untrained, held_out, 0, 6).ade;
  const double after = EvaluateGst(trained->first, held_out, 0, 6).ade;
  EXPECT_LT(after, 0.5 * before) << "untrained " << before << " m, trained " << after << " m";

  // Interrupted after 200 steps, then resumed: the same evaluations.
  o.out = dir + "/resumed";
  o.stop_after = 200;
  ASSERT_TRUE(TrainGst(o).ok());
  o.stop_after = 0;
  EXPECT_EQ(TrainGst(o).status().code(), absl::StatusCode::kAlreadyExists);
  o.resume = true;
  absl::StatusOr<TrainResult> resumed = TrainGst(o);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->best_ade, straight->best_ade);
  EXPECT_EQ(resumed->best_step, straight->best_step);
  const auto rows = [](const std::string& path) {
    std::ifstream in(path);
    std::vector<std::string> out;
    for (std::string line; std::getline(in, line);) out.push_back(line.substr(0, line.rfind(',')));
    return out;  // without the seconds column
  };
  EXPECT_EQ(rows(dir + "/resumed/train.csv"), rows(dir + "/straight/train.csv"));
}

}  // namespace
}  // namespace crowdrl::predictor
