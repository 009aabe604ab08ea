// The files of one run directory, in one place (docs/distributed.md, "Run
// directory"):
//
//   learner.lock         one learner at a time
//   config.textproto     the run's config
//   learner_state.txt    highest policy version and seed streams ever granted
//   curves.csv           a row per update
//   validation.csv       a row per validation (validation on)
//   checkpoints/         ckpt-<update>.pt (the last keep_last), best.pt, best.json
//   summary.json         written when the learner exits
//
// What is in each file and how a resumed run keeps it consistent lives here;
// the learner loop says when. Torch-free (tests/learner/run_directory_test.cc).
#ifndef CROWDRL_LEARNER_RUN_DIRECTORY_H_
#define CROWDRL_LEARNER_RUN_DIRECTORY_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "common/file_lock.h"
#include "crowdrl/v1/results.pb.h"
#include "learner/best_tracker.h"
#include "learner/update_stats.h"

namespace crowdrl::learner {

// learner_state.txt.
struct PersistedState {
  int64_t version_high = -1;  // -1: no state file
  uint64_t leases_issued = 0;
};

// What best.json records of the selection that chose best.pt.
struct BestInfo {
  int64_t update = -1;
  std::optional<double> mean_return;          // selected_by "training_return"
  std::optional<ValidationScore> validation;  // selected_by "validation"
};

// One row of curves.csv. Rates and the mean return are of the episodes that
// finished in this update's batch (empty cells when none did).
struct CurveRow {
  int64_t update = 0, policy_version = 0, env_steps = 0;
  double wall_time_s = 0, env_steps_per_s = 0;
  UpdateStats stats;
  int chunks = 0;
  double mean_policy_lag = 0;
  int64_t episodes = 0;
  double mean_return = 0, success_rate = 0, collision_rate = 0, timeout_rate = 0;
  int64_t dropped_chunks = 0;  // so far in this process
};

class RunDirectory {
 public:
  static const char* CurvesHeader();
  // A curves.csv line: "nan", "inf", "-inf" as such (a diverging run shows),
  // empty cells for the episode columns of an update without episodes.
  static std::string CurveLine(const CurveRow& row);

  explicit RunDirectory(std::string root) : root_(std::move(root)) {}

  const std::string& root() const { return root_; }
  std::string checkpoints() const { return root_ + "/checkpoints"; }
  std::string best_weights() const { return checkpoints() + "/best.pt"; }
  std::string best_info() const { return checkpoints() + "/best.json"; }
  std::string curves() const { return root_ + "/curves.csv"; }
  std::string validation() const { return root_ + "/validation.csv"; }
  std::string state() const { return root_ + "/learner_state.txt"; }
  std::string config() const { return root_ + "/config.textproto"; }
  std::string summary() const { return root_ + "/summary.json"; }

  // Creates the folders and takes learner.lock for this process's lifetime;
  // FAILED_PRECONDITION naming the directory when another learner holds it.
  absl::Status Acquire();

  // A new run: curves.csv (and validation.csv when `validation_header` is
  // not null) with only their headers; a best.pt, best.json or
  // validation.csv left by a run that died before its first checkpoint is
  // removed, since it belongs to a run that no longer exists.
  absl::Status StartFresh(const char* validation_header);
  // A resumed run redoes what came after its checkpoint: keeps the rows of
  // updates <= `updates` in curves.csv (and validation.csv when
  // `validation_header` is not null).
  absl::Status TruncateTo(int64_t updates, const char* validation_header);
  // summary.json describes a learner that exited; one left by an earlier
  // process would describe fewer updates than curves.csv, should this one
  // die without writing its own.
  absl::Status RemoveSummary();

  // DATA_LOSS naming the line for a file that does not parse; no file is a
  // state with version_high -1.
  absl::StatusOr<PersistedState> ReadState() const;
  absl::Status WriteState(const PersistedState& state) const;

  absl::Status AppendCurve(const CurveRow& row) const;
  absl::Status AppendValidation(const std::string& line) const;

  // best.json: NOT_FOUND when there is none (or no best.pt beside it),
  // DATA_LOSS for one without a finite score of its selection's kind.
  absl::StatusOr<BestInfo> ReadBestInfo() const;
  // best.json, atomically; call after best.pt is in place.
  absl::Status WriteBestInfo(const v1::BestCheckpointInfo& info) const;

 private:
  std::string root_;
  std::unique_ptr<FileLock> lock_;
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_RUN_DIRECTORY_H_
