// Crowd trajectories for training and evaluating trajectory predictors,
// recorded from the simulator exactly as CrowdEnv::history() shows them to a
// predictor: per frame (observation) every human's true position, whether
// the robot saw it, and its track id (a respawned human is a new track).
//
// Collection runs seeded episodes with a scripted robot (the ORCA robot by
// default, so the visibility pattern is a moving robot's): the same options
// give the same bytes. Optionally each frame also records the env's own
// const_vel predictions and the ground-truth ORCA roll-out (the "truth"
// predictor), for `crowdrl predictor eval`.
//
// A window at frame f (predictor/gst_model.h input) holds the humans seen at
// f (the ones a predictor is asked about), in index order, padded to the
// batch's widest window: frames f-T+1..f, a human valid where seen on its
// track at f; targets: its true displacements over f+1..f+K, masked where
// the episode ends or the track changes.
#ifndef CROWDRL_PREDICTOR_TRAJECTORIES_H_
#define CROWDRL_PREDICTOR_TRAJECTORIES_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "env/params.h"

namespace crowdrl::predictor {

struct TrajectoryData {
  int humans = 0;
  int horizon = 0;          // K of the recorded predictions (0: none recorded)
  double time_step = 0.25;  // s
  std::vector<float> positions;     // [F][H][2], m
  std::vector<uint8_t> visible;     // [F][H]
  std::vector<int32_t> tracks;      // [F][H]
  std::vector<int64_t> episode_starts;  // first frame of each episode, ascending
  std::vector<float> const_vel;     // [F][H][K][2] when recorded
  std::vector<float> truth;         // [F][H][K][2] when recorded
  std::string origin;               // how it was collected

  int64_t frames() const { return static_cast<int64_t>(visible.size()) / std::max(humans, 1); }
  int episodes() const { return static_cast<int>(episode_starts.size()); }
  // One past the last frame of episode e.
  int64_t EpisodeEnd(int e) const;
};

struct CollectOptions {
  env::EnvParams env;           // human_num, time_step, predict_steps, ...
  std::string robot = "orca";   // env::MakeRobotPolicy name
  uint32_t first_seed = 100000;
  int episodes = 100;
  bool record_predictions = false;  // const_vel and truth beside each frame
  // Called after each episode with (done, total).
  std::function<void(int, int)> progress;
};

absl::StatusOr<TrajectoryData> CollectTrajectories(const CollectOptions& options);

absl::Status SaveTrajectories(const std::string& path, const TrajectoryData& data);
// NOT_FOUND, DATA_LOSS (not a trajectory file or inconsistent sizes).
absl::StatusOr<TrajectoryData> LoadTrajectories(const std::string& path);

struct Windows {
  std::vector<int32_t> human;  // [B][H]: the data's human index, -1 = padding
  torch::Tensor positions;    // [B, T, H, 2]
  torch::Tensor valid;        // [B, T, H]
  torch::Tensor target;       // [B, K, H, 2] true displacements
  torch::Tensor target_mask;  // [B, K, H]
  torch::Tensor future;       // [B, K, H, 2] true positions
};

// Every frame index with at least one human seen there and one valid target.
std::vector<int64_t> WindowFrames(const TrajectoryData& data, int first_episode,
                                  int end_episode);
Windows MakeWindows(const TrajectoryData& data, const std::vector<int64_t>& frames,
                    int history, int horizon);

}  // namespace crowdrl::predictor

#endif  // CROWDRL_PREDICTOR_TRAJECTORIES_H_
