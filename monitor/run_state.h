// What a monitor knows of the runs on a domain, built from the messages it reads (already
// checked, common/wire_checks.h) and the time it read them: learning curves, throughput and
// health per process, the bottleneck verdict, the last published airspace. Transport-free: the
// monitor command feeds it, the terminal view, the dashboard and /metrics read it. Not
// thread-safe (the dashboard holds a mutex around it).
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/bottleneck.h"
#include "proto/wire.pb.h"

namespace skysep::monitor {

using Clock = std::chrono::steady_clock;

// A process is shown as silent once it has published nothing for this long (statuses come about
// once a second, so a dead process turns red within 5 s of its last message).
inline constexpr double kSilentAfterS = 3.0;
// Episodes kept per run for the curves (the page draws them all; 10,000 is the paper's run).
inline constexpr size_t kMaxEpisodesKept = 20000;

using skysep::BottleneckInputs;
using skysep::JudgeBottleneck;
using skysep::Verdict;

struct EpisodePoint {
  int64_t n = 0;  // 1, 2, ... in arrival order
  std::string actor;
  double reward = 0, intrusions = 0, drift_deg = 0;
  double los_per_aircraft_hour = 0, min_separation_frac = 0;
  bool has_safety = false;
  double t_s = 0;  // seconds since the monitor started
};

struct Seen {
  double last_s = -1;  // seconds since the monitor started; -1 never
  bool silent(double now_s) const { return last_s < 0 || now_s - last_s > kSilentAfterS; }
};

struct ActorView {
  Seen seen;
  std::optional<pb::ActorStatus> status;
  int64_t episodes = 0;
  double first_episode_s = -1;
};

struct RunState {
  std::deque<EpisodePoint> episodes;
  int64_t episodes_total = 0;               // the run's episodes seen (up to run.episodes)
  int64_t episodes_after_end = 0;           // reports of episodes that ended after the run's last
  std::map<std::string, ActorView> actors;  // by sender name
  std::optional<pb::ReplayStatus> replay;
  Seen replay_seen;
  std::map<int, pb::LearnerStatus> learners;  // by rank
  std::map<int, Seen> learners_seen;
  std::optional<pb::EpisodeTrajectory> airspace;  // the last one published
  bool stopped = false;
};

// `t` as the JSON the airspace view draws ({"frames", "num_aircraft", "airspace": [x, y, ...],
// "targets", "xy": frames x aircraft x (x, y), "conflict": "0110...", ...}); also what
// `skysep render --out x.json` writes.
std::string TrajectoryJson(const pb::EpisodeTrajectory& t);

// What the terminal line and the CSV row show of a run.
struct RunLine {
  double reward = 0, intrusions = 0, drift_deg = 0;  // the last 100 episodes' means
  size_t last_n = 0;
  pb::ReplayStatus replay;
  pb::LearnerStatus learner;  // rank 0's
};
RunLine SummaryOf(const RunState& r);
// One run's terminal view: a line, plus one per further learner rank.
std::string TerminalLine(const std::string& run, const RunState& r, const Verdict& v, double now_s);

class MonitorState {
 public:
  explicit MonitorState(Clock::time_point start = Clock::now()) : start_(start) {}

  void OnEpisode(const std::string& run, const std::string& sender, const pb::EpisodeReport& m,
                 Clock::time_point at);
  void OnActorStatus(const std::string& run, const std::string& sender, const pb::ActorStatus& m,
                     Clock::time_point at);
  void OnReplayStatus(const std::string& run, const pb::ReplayStatus& m, Clock::time_point at);
  void OnLearnerStatus(const std::string& run, const pb::LearnerStatus& m, Clock::time_point at);
  void OnTrajectory(const std::string& run, const pb::EpisodeTrajectory& m, Clock::time_point at);
  void OnStop(const std::string& run);
  // Messages refused because their run id (or sender name) is not a valid one (common/config.h,
  // ValidRunId): under `--run '*'` the run id is whatever a sender wrote, and it reaches the
  // page, /metrics and the terminal only as a valid id. The first is logged.
  int64_t refused_names() const { return refused_names_; }

  double SecondsAt(Clock::time_point t) const {
    return std::chrono::duration<double>(t - start_).count();
  }
  const std::map<std::string, RunState>& runs() const { return runs_; }
  const RunState* run(const std::string& id) const;
  Verdict VerdictOf(const std::string& run, double now_s) const;

  // The dashboard's view of one run as JSON: status, processes (with "silent"), verdict, and
  // the episodes numbered above `since` (the page asks only for what it lacks).
  std::string RunJson(const std::string& run, double now_s, int64_t since) const;
  // {"runs": [ids...]}.
  std::string RunsJson() const;
  // The airspace last published for `run`, as JSON in `render --out x.json`'s layout; "" none.
  std::string AirspaceJson(const std::string& run) const;
  // Every run in Prometheus' text exposition format (skysep_* with run, role and rank labels).
  std::string PrometheusText(double now_s) const;

 private:
  // The run's state, made on first sight; nullptr (the message dropped) for an invalid run id
  // or sender name.
  RunState* Admit(const std::string& run, const std::string& sender = "");

  Clock::time_point start_;
  std::map<std::string, RunState> runs_;
  int64_t refused_names_ = 0;
};

}  // namespace skysep::monitor
