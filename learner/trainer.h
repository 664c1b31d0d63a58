// The single-process trainer (`skysep train --transport inproc`): simulator, replay table and
// learner in one loop. The reference the distributed runtime must reproduce.
//
// Loop: E envs step in lockstep (E = actor.num_envs), the live actor chooses every action, each
// joint step goes into the replay table, and one SAC update runs per
// learner.update_every_env_steps joint steps once the table holds
// replay.min_size_transitions. Episodes all end together (fixed length), so checkpoints are
// taken between episodes: networks, optimisers, counters and RNG states. The replay table is
// saved with the last checkpoint of a run (replay/table_file.h); a resume from that checkpoint
// continues exactly as the uninterrupted run would, a resume from an earlier one refills the table.
#pragma once

#include <atomic>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "actor/torch_policy.h"
#include "common/nets/featurize.h"
#include "common/sim/env.h"
#include "common/sim/normalization.h"
#include "learner/checkpoint.h"
#include "learner/sac.h"
#include "replay/scene_buffer.h"

namespace skysep::learner {

class InprocTrainer {
 public:
  // Creates (or, with `resume`, continues) the run in `run_dir`: writes config.txtpb,
  // episodes.csv and, with each checkpoint, learning_curves.png there. Throws Error(kNotFound)
  // when resuming without a checkpoint and Error(kInvalidArgument) when the checkpoint's config
  // differs in its networks.
  InprocTrainer(const pb::Config& config, const std::string& run_dir, bool resume);

  // Trains until run.episodes episodes are done, or until *stop is set (it then finishes the
  // episodes under way). Writes a final checkpoint and the replay table.
  void Run(const std::atomic<bool>* stop);

  const TrainCounters& counters() const { return counters_; }
  const std::vector<sim::EpisodeMetrics>& history() const { return history_; }
  const Sac& sac() const { return *sac_; }

 private:
  void RunEpisodes();
  void WriteCheckpoint();
  void SaveTable();
  void RestoreTable();
  void Report(bool final);

  pb::Config config_;
  std::string run_dir_;
  sim::EnvParams params_;
  std::unique_ptr<sim::Normalizer> normalizer_;
  std::unique_ptr<nets::Featurizer> featurizer_;
  std::unique_ptr<Sac> sac_;
  std::unique_ptr<actor::TorchPolicy> policy_;
  std::unique_ptr<replay::SceneBuffer> buffer_;
  std::vector<sim::Env> envs_;
  sim::Rng sample_rng_;
  TrainCounters counters_;
  UpdateMetrics last_update_;
  std::vector<sim::EpisodeMetrics> history_;  // every episode of the run (from the CSV on resume)
  std::ofstream csv_;
  int64_t episodes_at_start_ = 0;
  int64_t updates_at_start_ = 0;
  int64_t agent_steps_ = 0;  // aircraft x env steps this session (scenes differ with mixed traffic)
  double started_s_ = 0;
  double last_report_s_ = 0;
  int64_t last_checkpoint_updates_ = 0;
};

}  // namespace skysep::learner
