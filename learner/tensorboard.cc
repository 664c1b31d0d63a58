#include "learner/tensorboard.h"

#include <chrono>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "common/error.h"
#include "common/log.h"
#include "learner/sac.h"
#include "proto/tensorboard.pb.h"

namespace skysep::learner {

namespace {

constexpr size_t kMeanOver = 100;  // Stable-Baselines3's ep_info_buffer

double WallNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

bool IsEpisodeTag(const std::string& tag) {
  return tag.rfind("rollout/", 0) == 0 || tag.rfind("skysep/episode/", 0) == 0 ||
         tag.rfind("skysep/ao100/", 0) == 0;
}

int64_t TrimEventFiles(const std::string& dir, int64_t episodes, int64_t updates) {
  int64_t dropped = 0;
  for (const std::string& path : tfevents::ListEventFiles(dir)) {
    tfevents::EventFile f;
    try {
      f = tfevents::ReadEventFile(path, /*allow_cut_tail=*/true);
    } catch (const Error& e) {
      throw Error(ErrorCode::kCorrupt,
                  fmt::format("{}; move it out of {} (TensorBoard reads every file there) or set "
                              "run.tensorboard = false to resume",
                              e.what(), dir));
    }
    std::vector<tfevents::Scalar> keep;
    for (const auto& s : f.scalars) {
      if (s.step <= (IsEpisodeTag(s.tag) ? episodes : updates)) keep.push_back(s);
    }
    const auto size = std::filesystem::file_size(path);
    const std::string tmp = path + ".trim";
    {
      std::filesystem::remove(tmp);
      tfevents::EventWriter w(tmp, f.file_wall_time);
      for (const auto& s : keep) w.Write(s);
      w.Flush();
    }
    if (keep.size() == f.scalars.size() && std::filesystem::file_size(tmp) == size) {
      std::filesystem::remove(tmp);  // nothing dropped, nothing cut: the file stays as it was
      continue;
    }
    std::filesystem::rename(tmp, path);
    dropped += static_cast<int64_t>(f.scalars.size() - keep.size());
  }
  return dropped;
}

RunTensorboard::RunTensorboard(const std::string& run_dir, bool resume, int64_t episodes,
                               int64_t updates) {
  const std::string dir = run_dir + "/" + kTensorboardDir;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(ErrorCode::kIo, fmt::format("cannot create '{}': {}", dir, ec.message()));
  if (resume) {
    const int64_t dropped = TrimEventFiles(dir, episodes, updates);
    if (dropped > 0) {
      log::Get("learner")->info(
          "tensorboard: dropped {} scalar(s) past the checkpoint (episode "
          "{}, update {}) from the older event files",
          dropped, episodes, updates);
    }
  }
  double wall = WallNow();
  std::string path = dir + "/" + tfevents::EventFileName(wall);
  // One file per start: a second start within the same second takes the next second's name.
  while (std::filesystem::exists(path)) {
    wall += 1;
    path = dir + "/" + tfevents::EventFileName(wall);
  }
  writer_ = std::make_unique<tfevents::EventWriter>(path, wall);
}

void RunTensorboard::Put(const char* tag, int64_t step, double value, double wall) {
  writer_->Write({tag, step, static_cast<float>(value), wall});
}

void RunTensorboard::Prime(double reward, double intrusions, double drift_deg) {
  recent_.push_back({reward, intrusions, drift_deg});
  if (recent_.size() > kMeanOver) recent_.pop_front();
}

void RunTensorboard::OnEpisode(int64_t episode, const pb::EpisodeReport& r) {
  Prime(r.reward(), r.intrusions(), r.drift_deg());
  Three mean{0, 0, 0};
  for (const Three& t : recent_) {
    mean.reward += t.reward / static_cast<double>(recent_.size());
    mean.intrusions += t.intrusions / static_cast<double>(recent_.size());
    mean.drift_deg += t.drift_deg / static_cast<double>(recent_.size());
  }
  const double wall = WallNow();
  Put("rollout/ep_rew_mean", episode, mean.reward, wall);
  Put("skysep/ao100/intrusions", episode, mean.intrusions, wall);
  Put("skysep/ao100/drift_deg", episode, mean.drift_deg, wall);
  Put("skysep/episode/reward", episode, r.reward(), wall);
  Put("skysep/episode/intrusions", episode, r.intrusions(), wall);
  Put("skysep/episode/drift_deg", episode, r.drift_deg(), wall);
  if (r.aircraft_hours() > 0) {
    Put("skysep/episode/los_events", episode, static_cast<double>(r.los_events()), wall);
    Put("skysep/episode/los_per_aircraft_hour", episode,
        static_cast<double>(r.los_events()) / r.aircraft_hours(), wall);
    Put("skysep/episode/min_separation_frac", episode, r.min_separation_frac(), wall);
    if (shield_dt_s_ > 0) {
      Put("skysep/episode/shield_share", episode,
          static_cast<double>(r.shield_overrides()) * shield_dt_s_ / (r.aircraft_hours() * 3600.0),
          wall);
    }
  }
  writer_->Flush();
}

void RunTensorboard::OnUpdates(int64_t updates, const UpdateMetrics& m, double updates_per_s,
                               bool bf16, double policy_lag, double wait_fraction) {
  const double wall = WallNow();
  Put("train/critic_loss", updates, m.critic_loss, wall);
  Put("train/actor_loss", updates, m.actor_loss, wall);
  Put("train/ent_coef", updates, m.alpha, wall);
  Put("train/ent_coef_loss", updates, m.alpha_loss, wall);
  Put("train/value_loss", updates, m.value_loss, wall);
  Put("skysep/train/entropy", updates, m.entropy, wall);
  Put("skysep/train/q_mean", updates, m.q_mean, wall);
  Put("skysep/train/actor_grad_norm", updates, m.actor_grad_norm, wall);
  Put("skysep/train/critic_grad_norm", updates, m.critic_grad_norm, wall);
  Put("skysep/learner/updates_per_s", updates, updates_per_s, wall);
  Put("skysep/learner/bf16", updates, bf16 ? 1 : 0, wall);
  Put("skysep/learner/policy_lag", updates, policy_lag, wall);
  Put("skysep/learner/wait_fraction", updates, wait_fraction, wall);
  writer_->Flush();
}

}  // namespace skysep::learner
