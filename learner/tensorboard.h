// A run's TensorBoard event files (run.tensorboard): run_dir/tensorboard/events.out.tfevents.*,
// written by the learner (rank 0) beside episodes.csv. Per episode (step = the episode's number)
// the paper's three measures and the actors' safety measures, raw and as 100-episode means under
// Stable-Baselines3's names (rollout/ep_rew_mean); per run.tensorboard_every_updates updates
// (step = updates) the losses, alpha, entropy, Q, gradient norms, updates/s and precision
// (train/critic_loss, train/ent_coef as Stable-Baselines3 names them, the rest under skysep/).
// A resume writes a new file and first drops from the older files every scalar past the
// checkpoint, so each tag's steps stay strictly increasing over the files in name order.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>

#include "common/tfevents.h"
#include "proto/wire.pb.h"

namespace skysep::learner {

struct UpdateMetrics;

inline constexpr const char* kTensorboardDir = "tensorboard";

// True for the tags whose step is an episode number; the others count updates.
bool IsEpisodeTag(const std::string& tag);

// Rewrites each event file in `dir` without the scalars past a checkpoint at `episodes` and
// `updates` (a file cut short by a crash loses its cut record); files with nothing to drop are
// left as they are. Returns the scalars dropped. Throws Error(kCorrupt) for a file damaged before
// its end, naming it and how to go on.
int64_t TrimEventFiles(const std::string& dir, int64_t episodes, int64_t updates);

class RunTensorboard {
 public:
  // Opens a new event file in run_dir/tensorboard (created). With resume, first trims the older
  // files to the checkpoint's `episodes` and `updates`; the 100-episode means start again from
  // the history the caller passes to Prime. Throws Error(kIo).
  RunTensorboard(const std::string& run_dir, bool resume, int64_t episodes, int64_t updates);

  // The episodes before a resume, oldest first, so the first means after it cover 100 episodes.
  void Prime(double reward, double intrusions, double drift_deg);
  void OnEpisode(int64_t episode, const pb::EpisodeReport& r);
  // Also writes each episode's shield share (overrides per aircraft-step of dt_s seconds).
  void set_shielded(double dt_s) { shield_dt_s_ = dt_s; }
  // `updates_per_s` over the interval since the previous call.
  void OnUpdates(int64_t updates, const UpdateMetrics& m, double updates_per_s, bool bf16,
                 double policy_lag, double wait_fraction);
  const std::string& path() const { return writer_->path(); }

 private:
  std::unique_ptr<tfevents::EventWriter> writer_;
  double shield_dt_s_ = 0;  // 0 = no shield
  struct Three {
    double reward, intrusions, drift_deg;
  };
  std::deque<Three> recent_;  // the last 100 episodes
  void Put(const char* tag, int64_t step, double value, double wall);
};

}  // namespace skysep::learner
