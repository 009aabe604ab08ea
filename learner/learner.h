// The learner process: the gRPC server, the ingestion loop that turns actor
// chunks into PPO updates (sync or async mode), the weight broadcast,
// checkpoints and the training curves. Everything LibTorch runs on the
// thread that calls Run(); the gRPC handlers only touch the LearnerHub.
//
// Run directory:
//   config.textproto      the effective run config
//   curves.csv            one row per update (docs/distributed.md lists the columns)
//   checkpoints/ckpt-*.pt periodic, on SIGTERM / SIGINT and at the end
//   checkpoints/best.pt   the weights with the best validation success rate
//                         (checkpoint.validate_every_updates), else the best
//                         moving-average training return (best_window); no
//                         optimizer state
//   checkpoints/best.json its update, env steps and score (selected_by says which)
//   validation.csv        one row per validation (checkpoint.validate_every_updates)
//   learner_state.txt     highest policy version and seed streams ever used,
//                         so a restarted learner never reuses either
//   summary.json          counters at exit
#ifndef CROWDRL_LEARNER_LEARNER_H_
#define CROWDRL_LEARNER_LEARNER_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <torch/torch.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/base/thread_annotations.h"
#include "common/metrics.h"
#include "common/mutex.h"
#include "common/protocol.h"
#include "crowdrl/v1/config.pb.h"
#include "learner/batch_assembler.h"
#include "learner/best_checkpoint.h"
#include "learner/checkpoint.h"
#include "learner/hub.h"
#include "learner/learner_metrics.h"
#include "learner/ppo.h"
#include "learner/run_directory.h"
#include "learner/server.h"
#include "policy/matmul_metrics.h"

namespace crowdrl::learner {

// What the progress line and the tests read.
struct LearnerProgress {
  TrainingCounters counters;
  int64_t budget_env_steps = 0;
  double wall_s = 0.0;             // since Run() started
  double env_steps_per_s = 0.0;    // consumed, since Run() started
  double recent_return = 0.0;      // mean over the last 100 finished episodes
  double recent_success = 0.0;     // success rate over them
  int64_t recent_episodes = 0;     // how many (<= 100)
  int64_t chunks_used = 0;
  std::map<std::string, int64_t> dropped_by_reason;  // decided by the loop
  int connected_actors = 0;
  PpoStats last;
};

struct LearnerOptions {
  std::string run_dir;
  std::string listen = "127.0.0.1:0";
  // Continue from the newest checkpoint in run_dir (start fresh if there is
  // none). Without it, a run_dir that already has checkpoints is refused.
  bool resume = false;
  int torch_threads = 0;  // 0: LibTorch's default
  // Called after every update on the learner thread.
  std::function<void(const LearnerProgress&)> on_update;
  // Stop after this many updates in this process (0 = budget only; tests).
  int64_t max_updates = 0;
  // After the run ends, how long to wait for actors to disconnect.
  double drain_s = 5.0;
  // Before the first update, wait (up to wait_for_actors_s) until this many
  // actors hold a lease, so that a local run with N actors does not start
  // with whichever actor came up first (in sync mode one actor alone can fill
  // the batch, and the run would depend on start-up timing). 0: no wait.
  int wait_for_actors = 0;
  double wait_for_actors_s = 120.0;
  // HOST:PORT of the Prometheus endpoint (port 0: any free one); empty: none.
  std::string metrics_address;
  // TLS / client certificates / shared token (common/security.h); null:
  // plaintext and no checks.
  std::shared_ptr<const ServerSecurity> security;
};

// The newest checkpoint under <run_dir>/checkpoints, if any.
std::optional<std::string> LatestCheckpoint(const std::string& run_dir);

class Learner {
 public:
  // Validates, prepares the run directory, restores a checkpoint (resume),
  // starts listening and publishes the first version.
  static absl::StatusOr<std::unique_ptr<Learner>> Create(const v1::RunConfig& config,
                                                         LearnerOptions options);
  ~Learner();

  int port() const { return server_->port(); }
  // HOST:PORT the metrics are served on (empty without metrics).
  std::string metrics_address() const {
    return metrics_server_ != nullptr ? metrics_server_->address() : std::string();
  }
  // Trains until ppo.total_env_steps, max_updates or a stop signal, then
  // checkpoints, tells the actors the run finished and stops the server.
  absl::Status Run();
  LearnerProgress progress() const;
  // The checkpoint written last (empty before the first).
  const std::string& last_checkpoint() const { return last_checkpoint_; }
  bool resumed() const { return resumed_; }

 private:
  Learner(const v1::RunConfig& config, LearnerOptions options, policy::ActorCritic net);
  absl::Status Prepare();
  // Loads the newest checkpoint that reads back (net, optimizer, generator,
  // counters); unreadable newer ones are moved aside. Returns its path.
  absl::StatusOr<std::string> RestoreNewestUsable();
  // Accept or drop one chunk (sync / async rules); acknowledges it.
  void Process(QueuedChunk queued);
  void Ack(const QueuedChunk& q, bool accepted, int code, const std::string& reason,
           int64_t env_steps, bool send_more = false);
  void Drop(const QueuedChunk& q, ChunkRefusal refusal);
  absl::Status Update();
  // Counts chunks the loop drops (summary.json and Prometheus).
  void CountDropped(ChunkRefusal refusal, int64_t chunks);
  absl::Status WriteCheckpoint();
  absl::Status WriteState() ABSL_LOCKS_EXCLUDED(state_mu_);
  absl::Status AppendCurve(const PpoStats& stats, const std::vector<v1::EpisodeOutcome>& episodes,
                           double mean_lag, int chunks);
  absl::Status WriteSummary(const absl::Status& run_status);
  void Publish();
  void SyncMetrics();

  v1::RunConfig config_;
  LearnerOptions options_;
  RunDirectory dir_;  // options_.run_dir, locked by Prepare()
  PpoLearner ppo_;
  TrainingCounters counters_;
  // Highest version ever published and seed streams ever granted in this run
  // dir (written by the learner thread and the Register handler).
  std::atomic<int64_t> version_high_{0};
  std::atomic<uint64_t> leases_issued_{0};
  Mutex state_mu_;  // one writer of learner_state.txt at a time (guards the file)
  std::unique_ptr<MetricsServer> metrics_server_;
  std::unique_ptr<LearnerMetrics> metrics_;
  std::unique_ptr<policy::MatmulMetrics> matmul_metrics_;  // with metrics_
  std::unique_ptr<LearnerHub> hub_;
  std::unique_ptr<LearnerServer> server_;
  bool resumed_ = false;
  std::string last_checkpoint_;
  std::chrono::steady_clock::time_point start_, last_checkpoint_time_;
  int64_t start_env_steps_ = 0;

  BatchAssembler assembler_;  // the batch being assembled (calls ppo_ and hub_)

  std::deque<v1::EpisodeOutcome> recent_;  // last 100 episodes
  BestCheckpoint best_;                     // checkpoints/best.pt
  int64_t chunks_used_ = 0;
  std::map<std::string, int64_t> dropped_;
  mutable Mutex progress_mu_;
  LearnerProgress progress_ ABSL_GUARDED_BY(progress_mu_);  // the copy progress() reads
};

}  // namespace crowdrl::learner

#endif  // CROWDRL_LEARNER_LEARNER_H_
