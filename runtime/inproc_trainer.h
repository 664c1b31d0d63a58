// The single-process trainer (`skysep train --transport inproc`): the distributed runtime's
// three loops (actor runner, replay server, learner loop) composed over the in-memory
// transport and stepped in a fixed order, so that one seed gives one run.
//
// Each round: the actor steps its E envs (E = actor.num_envs) and publishes their records;
// the replay server stores them; one SAC update runs per learner.update_every_env_steps env
// steps once the table holds replay.min_size_transitions (the learner requests a batch and the
// replay answers within the request); the learner logs the episodes that ended. Episodes all
// end together (fixed length), and at each such boundary the learner publishes its weights
// (also every learner.publish_every_updates updates) and, when due, checkpoints: networks,
// optimisers, counters, env, sampling and torch RNG states. The replay table is saved after the
// run's last checkpoint; a resume from that checkpoint continues exactly as the uninterrupted
// run would; without the table it refills; a table older than the checkpoint is refused unless
// accepted (as the replay process does).
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "common/sim/metrics.h"
#include "learner/checkpoint_meta.h"
#include "proto/config.pb.h"

namespace skysep::learner {
class Sac;
}

namespace skysep::runtime {

class InprocTrainer {
 public:
  // Creates (or, with `resume`, continues) the run in `run_dir`: writes config.txtpb,
  // episodes.csv and, with each checkpoint, learning_curves.png there. Throws Error(kNotFound)
  // when resuming without a checkpoint and Error(kInvalidArgument) when the checkpoint's config
  // differs in its networks or envs, or when the replay table is older than the checkpoint and
  // not `accept_older_table` (replay::PrepareTable: the replay process's policy).
  InprocTrainer(const pb::Config& config, const std::string& run_dir, bool resume,
                bool accept_older_table = false);
  ~InprocTrainer();

  // Trains until run.episodes episodes are done, or until *stop is set (it then finishes the
  // episodes under way). Writes a final checkpoint and the replay table.
  void Run(const std::atomic<bool>* stop);

  learner::TrainCounters counters() const;
  const std::vector<sim::EpisodeMetrics>& history() const;
  const learner::Sac& sac() const;

 private:
  struct Parts;
  void Round();
  void Checkpoint();

  pb::Config config_;
  std::string run_dir_;
  std::unique_ptr<Parts> p_;
  int64_t env_steps_ = 0;
  int64_t last_checkpoint_updates_ = 0;
};

}  // namespace skysep::runtime
