// The learner's work, transport-free: batches from a BatchSource, SAC updates, weights
// published every learner.publish_every_updates updates, checkpoints every
// learner.checkpoint_every_updates, and the run's episode log (episodes.csv, one schema for
// every way of training) from the actors' reports. Not thread-safe.
#pragma once

#include <chrono>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/nets/featurize.h"
#include "common/run_lock.h"
#include "common/sim/metrics.h"
#include "common/sim/normalization.h"
#include "common/transport.h"
#include "learner/batch_source.h"
#include "learner/checkpoint.h"
#include "learner/sac.h"
#include "learner/tensorboard.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"

namespace skysep::learner {

// How a loop checkpoints. The distributed learner takes checkpoints as updates come; the
// single-process trainer only between episodes, with its own state added.
struct LearnerOptions {
  bool periodic_checkpoints = true;  // every learner.checkpoint_every_updates, within Step
  std::function<void(CheckpointMeta*)> checkpoint_extras;  // fills what else the meta holds
  // Data-parallel learners (learner.num_learners > 1); not owned. Rank 0 alone reads the
  // checkpoint, publishes weights, writes checkpoints and the episode log; it sends every
  // other rank its networks, optimiser states and normalisation at start.
  Collective* collective = nullptr;
};

// Why a rank wants the learner group to stop (its vote in Step).
enum class StopVote : int64_t { kNone = 0, kDone = 1, kStopRequested = 2, kToldToStop = 3 };

class LearnerLoop {
 public:
  // Writes config.txtpb and episodes.csv in `run_dir`; with `resume`, loads the checkpoint
  // there (networks, optimisers, counters, normalisation) and keeps the CSV rows up to it.
  // Rank 0 first locks the directory (common/run_lock.h). Throws Error(kUnavailable) when
  // another process trains the run, Error(kNotFound) without a checkpoint,
  // Error(kInvalidArgument) when its networks differ from the config's, Error(kCorrupt) when it
  // is damaged.
  LearnerLoop(const pb::Config& config, const std::string& run_dir, bool resume,
              BatchSource* source, Publisher<pb::Weights>* weights, LearnerOptions options = {});

  // Publishes the current actor weights (version = updates).
  void PublishWeights();
  enum class StepResult { kWaiting, kUpdated, kStop };
  // Waits up to `timeout` for a batch and, when one comes, updates once (kUpdated); kWaiting
  // when none came. With a collective the ranks first vote, each once it has a batch or with
  // `vote` at once: any vote to stop stops them all at the same update (kStop, votes()).
  // Every learner.checksum_every_updates updates they compare their networks and throw
  // Error(kInternal) naming the first that differs.
  StepResult Step(std::chrono::milliseconds timeout, StopVote vote = StopVote::kNone);
  // Each rank's vote at the last kStop.
  const std::vector<StopVote>& votes() const { return votes_; }
  int rank() const { return collective_ ? collective_->rank() : 0; }
  Collective* collective() const { return collective_; }
  // Logs an actor's finished episode; once run.episodes are logged, further reports are not.
  void OnEpisode(const pb::EpisodeReport& report);
  // run.episodes episodes reported.
  bool done() const { return episodes_ >= config_.run().episodes(); }
  void Checkpoint();
  // Rates since the previous call.
  pb::LearnerStatus Status();

  int64_t updates() const { return sac_->updates(); }
  const Sac& sac() const { return *sac_; }
  int64_t episodes() const { return episodes_; }
  const std::vector<sim::EpisodeMetrics>& history() const { return history_; }

 private:
  pb::Config config_;
  std::string run_dir_;
  std::unique_ptr<RunLock> lock_;  // rank 0: this process owns the run directory
  sim::EnvParams params_;
  std::unique_ptr<sim::Normalizer> normalizer_;
  std::unique_ptr<nets::Featurizer> featurizer_;
  std::unique_ptr<Sac> sac_;
  BatchSource* source_;
  Publisher<pb::Weights>* weights_;
  LearnerOptions options_;
  std::ofstream csv_;
  std::vector<sim::EpisodeMetrics> history_;
  UpdateMetrics last_;
  int64_t episodes_ = 0;
  int64_t last_checkpoint_ = 0;
  int64_t kept_actor_bucket_ = 0;  // episodes_ / run.keep_actor_every_episodes at the last kept
  double lag_sum_ = 0;
  int64_t lag_count_ = 0;
  double wait_s_ = 0;
  std::chrono::steady_clock::time_point status_time_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  int64_t status_updates_ = 0;
  Collective* collective_ = nullptr;
  int64_t group_episodes_ = 0;  // rank 0's episode count at the last vote
  std::vector<StopVote> votes_;
  Collective::Stats status_collective_;
  // run.tensorboard on rank 0; its interval's rates, apart from Status()'s.
  std::unique_ptr<RunTensorboard> tensorboard_;
  std::chrono::steady_clock::time_point tb_time_ = std::chrono::steady_clock::now();
  int64_t tb_updates_ = 0;
  double tb_lag_sum_ = 0, tb_wait_s_ = 0;
  int64_t tb_lag_count_ = 0;
  void WriteUpdateScalars();

  bool Vote(StopVote vote);
  void CompareChecksums();
  void ShareState(pb::NormStats* normstats);
};

}  // namespace skysep::learner
