// The learner process's work over the transport seam: SAC updates from the batch source,
// the actors' episode reports into the run's episode log, status each second, progress every
// 5 s, until run.episodes are logged, the process's stop request, or a stop message on the
// control topic (from an earlier life of this learner or an operator's tool speaking as it).
// Ends with a checkpoint. The single-process trainer calls TakeEpisodes and Report.
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "common/transport.h"
#include "learner/learner_loop.h"
#include "proto/config.pb.h"
#include "proto/status.pb.h"
#include "proto/wire.pb.h"

namespace skysep::learner {

struct LearnerTopics {
  Subscriber<pb::EpisodeReport>* episodes = nullptr;
  Subscriber<pb::RunControl>* control = nullptr;
  Publisher<pb::LearnerStatus>* status = nullptr;
  // Optional: the replay's and the actors' statuses, for the bottleneck verdict on rank 0's
  // progress line (common/bottleneck.h).
  Subscriber<pb::ReplayStatus>* replay_status = nullptr;
  Subscriber<pb::ActorStatus>* actor_status = nullptr;
  // Optional (the run's learner: rank 0 of a process run): where Run ends by telling every
  // process to stop; it waits up to 5 s for every reader to acknowledge.
  Publisher<pb::RunControl>* stop_out = nullptr;
};

class LearnerRunner {
 public:
  LearnerRunner(const pb::Config& config, LearnerLoop* loop, LearnerTopics topics,
                const std::atomic<bool>* stop);

  enum class Outcome { kDone, kStopped, kToldToStop };
  // Publishes the current weights, trains until the run ends, writes a checkpoint. With
  // data-parallel learners every rank runs one; rank 0 decides when the run is done (episodes
  // are its topic alone), any rank's stop request stops them all. When the group fails (a rank
  // gone or hung past learner.collective_timeout_s), rank 0 writes a checkpoint and every
  // survivor throws Error(kUnavailable) naming the lost ranks. Then publishes the run's stop
  // (topics.stop_out).
  Outcome Run();

  // Logs the episode reports that arrived within `timeout`. An actor numbers each env's
  // episodes consecutively: the numbers one skips were lost on the bus; they are counted, and
  // said once per actor (a warning and a row "lost-reports" in events.csv).
  void TakeEpisodes(std::chrono::milliseconds timeout);
  int64_t lost_reports() const { return lost_reports_; }
  // Publishes the status (each second) and logs progress (every 5 s, or now with `final`):
  // episodes, the last 100 episodes' means, updates/s, ETA.
  void Report(bool final = false);

 private:
  pb::Config config_;
  LearnerLoop* loop_;
  LearnerTopics topics_;
  const std::atomic<bool>* stop_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_status_ = started_, last_log_ = started_;
  int64_t episodes_at_start_;
  int64_t updates_at_start_;
  pb::LearnerStatus status_;
  // The newest replay and actor statuses and when they came (for the verdict).
  std::optional<pb::ReplayStatus> replay_;
  std::chrono::steady_clock::time_point replay_at_;
  std::map<std::string, std::pair<double, std::chrono::steady_clock::time_point>> actors_held_;
  std::string Verdict();
  void CheckEpisodeNumber(const Received<pb::EpisodeReport>& e);
  void WarnSilentActors(std::chrono::steady_clock::time_point now);
  // Per (sender, env): the next episode number expected. Not per writer: an actor that joins
  // the bus again (a new DDS writer) numbers on.
  std::map<std::pair<std::string, uint32_t>, uint64_t> next_episode_;
  std::set<std::string> lost_said_;    // senders whose lost reports were said
  std::set<std::string> silent_said_;  // actors said to be silent, until heard again
  int64_t lost_reports_ = 0;
  double shield_overrides_ = 0, shield_steps_ = 0;  // aircraft-steps, reports received
};

}  // namespace skysep::learner
