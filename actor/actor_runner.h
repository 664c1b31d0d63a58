// An actor process's work over the transport seam: it waits for the learner's first weights
// and for the replay service, then steps its ActorLoop while the replay's permit says so,
// applying new weights between steps, until the run stops (the learner's stop message on the
// control topic, or the process's stop request). The single-process trainer calls Step.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <optional>
#include <string>

#include "actor/actor_loop.h"
#include "common/transport.h"
#include "proto/status.pb.h"

namespace skysep::actor {

// How long a step message may wait for the replay's acknowledgement (its permit, once a
// second) before the actor holds, and before it joins the bus again.
inline constexpr std::chrono::seconds kUnacknowledgedHold{5};
inline constexpr std::chrono::seconds kUnacknowledgedRejoin{30};

struct ActorTopics {
  Publisher<pb::StepBatch>* steps = nullptr;
  Publisher<pb::EpisodeReport>* episodes = nullptr;
  Subscriber<pb::Weights>* weights = nullptr;
  Subscriber<pb::InsertPermit>* permit = nullptr;
  Subscriber<pb::RunControl>* control = nullptr;
  // Optional: this actor's status about once a second (Run), and actor 0's trajectories.
  Publisher<pb::ActorStatus>* status = nullptr;
  Publisher<pb::EpisodeTrajectory>* trajectories = nullptr;
  // Optional: leaves the bus and joins it again (a new DDS participant), these topics bound to
  // the new one; called with the reason when a peer seems to have lost its match with this
  // actor while this actor kept it.
  std::function<void(const std::string&)> rejoin = nullptr;
  // Optional: called when the readers match again after a loss, before anything is sent: sends
  // again what the replay had not accepted.
  std::function<void()> resync = nullptr;
  // Optional, together: the last step-message number the replay's permit says it accepted from
  // this actor (the messages it covers need no resend), and how long the oldest step message it
  // has not acknowledged has waited (zero: none). Past kUnacknowledgedHold the actor holds;
  // past kUnacknowledgedRejoin it joins the bus again (the replay's permits no longer reach it).
  std::function<void(uint64_t)> steps_accepted = nullptr;
  std::function<std::chrono::steady_clock::duration()> steps_unacknowledged_for = nullptr;
};

class ActorRunner {
 public:
  // `stop`: the process's stop request.
  ActorRunner(const pb::Config& config, uint32_t actor_id, ActorTopics topics,
              const std::atomic<bool>* stop);

  // Until the run stops. Returns what this actor did.
  pb::ActorLedger Run();

  // Applies the newest weights that arrived within `timeout` (a rejected one is logged and
  // the weights in use stay). Reads the permit. Steps once when the replay accepts. True when
  // it stepped.
  bool Step(std::chrono::milliseconds timeout);

  bool Stopped();  // the control topic said stop, or the process's stop request is set
  const ActorLoop& loop() const { return loop_; }
  ActorLoop& loop() { return loop_; }
  const std::string& name() const { return name_; }

 private:
  void ApplyWeights(std::chrono::milliseconds timeout);
  void ReadPermit(std::chrono::milliseconds timeout);
  // Whether the step and episode-report topics each have a matched reader; says when one is
  // lost and when it is back.
  bool ReadersMatched();
  // Whether the replay has acknowledged every step message older than kUnacknowledgedHold;
  // says when not.
  bool StepsAcknowledged();
  // Every 10 s: a reader unmatched for 30 s, a step message the replay has not acknowledged
  // for kUnacknowledgedRejoin, or what was sent still not acknowledged by DDS within 1 s at
  // three checks in a row, calls topics.rejoin.
  void CheckBus();

  std::string name_;
  std::string where_;  // "run 'R' on DDS domain D", for what it waits for
  ActorTopics topics_;
  const std::atomic<bool>* stop_;
  bool told_to_stop_ = false;
  ActorLoop loop_;
  bool accepting_ = false;
  double held_back_s_ = 0;
  std::optional<std::chrono::steady_clock::time_point> readers_lost_since_;
  bool unacknowledged_hold_ = false;
  std::chrono::steady_clock::time_point next_bus_check_ = std::chrono::steady_clock::now();
  int unacked_checks_ = 0;
  int rejoins_ = 0;
  // The last status's counters.
  std::chrono::steady_clock::time_point status_time_ = std::chrono::steady_clock::now();
  int64_t status_steps_ = 0;
  double status_held_s_ = 0;
  int num_aircraft_ = 0;
  void PublishStatus();
};

}  // namespace skysep::actor
