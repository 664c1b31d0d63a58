#include "actor/actor_runner.h"

#include <algorithm>
#include <thread>

#include <fmt/format.h>

#include "common/config.h"
#include "common/error.h"
#include "common/log.h"

namespace skysep::actor {
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

ActorRunner::ActorRunner(const pb::Config& config, uint32_t actor_id, ActorTopics topics,
                         const std::atomic<bool>* stop)
    : name_("actor-" + std::to_string(actor_id)),
      where_(fmt::format("run '{}' on DDS domain {}", config.run().run_id(),
                         DomainId(config.transport(), config.run().run_id()))),
      topics_(topics),
      stop_(stop),
      loop_(config, actor_id, topics.steps, topics.episodes),
      num_aircraft_(config.env().num_aircraft()) {
  if (actor_id == 0 && topics.trajectories != nullptr) {
    loop_.set_trajectory_sink(topics.trajectories, config.actor().trajectory_every_episodes());
  }
}

void ActorRunner::PublishStatus() {
  const auto now = Clock::now();
  const double dt = std::chrono::duration<double>(now - status_time_).count();
  if (topics_.status == nullptr || dt < 1.0) return;
  pb::ActorStatus s;
  s.set_actor_id(loop_.actor_id());
  s.set_num_envs(loop_.num_envs());
  s.set_env_steps(loop_.env_steps());
  s.set_episodes(loop_.episodes());
  s.set_env_steps_per_s(static_cast<double>(loop_.env_steps() - status_steps_) / dt);
  // Each env step is one joint transition of (at most) env.num_aircraft agents.
  s.set_transitions_per_s(static_cast<double>(loop_.env_steps() - status_steps_) * num_aircraft_ /
                          dt);
  s.set_held_fraction(std::clamp((held_back_s_ - status_held_s_) / dt, 0.0, 1.0));
  s.set_policy_version(loop_.policy_version());
  topics_.status->Publish(s);
  status_time_ = now;
  status_steps_ = loop_.env_steps();
  status_held_s_ = held_back_s_;
}

bool ActorRunner::Stopped() {
  for (const auto& m : topics_.control->Take(0ms)) {
    if (m.message.stop()) told_to_stop_ = true;
  }
  return told_to_stop_ || stop_->load();
}

void ActorRunner::ApplyWeights(std::chrono::milliseconds timeout) {
  for (const auto& w : topics_.weights->Take(timeout)) {
    try {
      loop_.ApplyWeights(w.message);
    } catch (const Error& e) {
      log::Get("actor")->warn("{}: ignored weights version {} from '{}': {}", name_,
                              w.message.version(), w.sender, e.what());
    }
  }
}

void ActorRunner::ReadPermit(std::chrono::milliseconds timeout) {
  for (const auto& m : topics_.permit->Take(timeout)) {
    accepting_ = m.message.accepting();
    if (!topics_.steps_accepted) continue;
    for (const auto& s : m.message.last_step_messages()) {
      if (s.sender() == name_) topics_.steps_accepted(s.seq());
    }
  }
}

bool ActorRunner::StepsAcknowledged() {
  if (!topics_.steps_unacknowledged_for) return true;
  const auto waited = topics_.steps_unacknowledged_for();
  if (waited < kUnacknowledgedHold) {
    if (unacknowledged_hold_) {
      log::Get("actor")->info("{}: the replay acknowledged the step messages; stepping on", name_);
      unacknowledged_hold_ = false;
    }
    return true;
  }
  if (!unacknowledged_hold_) {
    unacknowledged_hold_ = true;
    log::Get("actor")->warn(
        "{}: the replay has not acknowledged step messages for {:.1f} s; "
        "holding until it does, so that they can be sent again if lost",
        name_, std::chrono::duration<double>(waited).count());
  }
  return false;
}

// Both topics are volatile: what is written while no reader is matched is lost. Discovery can
// lose a reader for a while (its process's lease expired while it or this one was starved of
// CPU); the actor holds until the reader is back.
bool ActorRunner::ReadersMatched() {
  const bool steps = topics_.steps->WaitForReaders(1, 0ms);
  const bool episodes = topics_.episodes->WaitForReaders(1, 0ms);
  const auto now = Clock::now();
  if (steps && episodes) {
    if (readers_lost_since_) {
      log::Get("actor")->info("{}: readers matched again after {:.1f} s; stepping on", name_,
                              std::chrono::duration<double>(now - *readers_lost_since_).count());
      readers_lost_since_.reset();
      if (topics_.resync) topics_.resync();
    }
    return true;
  }
  if (!readers_lost_since_) {
    readers_lost_since_ = now;
    log::Get("actor")->warn(
        "{}: {} no longer matched (DDS discovery lost it); holding until it "
        "is back, so that nothing is sent to no one",
        name_,
        !steps ? "the replay's step-record reader is" : "the learner's episode-report reader is");
  }
  return false;
}

// A match one side lost and the other kept: a lease that expired while a process was starved
// of CPU, after which (with DDS Security) the new handshake can time out for good. The peer
// then neither reads nor acknowledges what this actor sends, while its readers still look
// matched here. Joining the bus again (a new participant) makes a new match on both sides.
void ActorRunner::CheckBus() {
  if (!topics_.rejoin) return;
  const auto now = Clock::now();
  if (now < next_bus_check_) return;
  next_bus_check_ = now + 10s;
  std::string why;
  if (readers_lost_since_ && now - *readers_lost_since_ >= 30s) {
    why = "a reader has been unmatched for 30 s";
  } else if (topics_.steps_unacknowledged_for &&
             topics_.steps_unacknowledged_for() >= kUnacknowledgedRejoin) {
    why = "the replay has not acknowledged step messages for 30 s";
  } else if (!topics_.steps->WaitForAcks(1s) || !topics_.episodes->WaitForAcks(1s)) {
    if (++unacked_checks_ >= 3) {
      why = "what it sent was still not acknowledged at three checks 10 s apart";
    }
  } else {
    unacked_checks_ = 0;
  }
  if (why.empty()) return;
  log::Get("actor")->warn(
      "{}: {} (a peer lost its DDS match with this actor); joining the run "
      "again with a new DDS participant",
      name_, why);
  topics_.rejoin(why);
  ++rejoins_;
  unacked_checks_ = 0;
  readers_lost_since_.reset();  // rejoin sent again what was lost
  next_bus_check_ = Clock::now() + 10s;
}

bool ActorRunner::Step(std::chrono::milliseconds timeout) {
  ApplyWeights(0ms);
  ReadPermit(timeout);
  if (!accepting_ || !loop_.has_weights()) return false;
  if (!ReadersMatched() || !StepsAcknowledged()) {
    std::this_thread::sleep_for(20ms);
    return false;
  }
  loop_.Step();
  return true;
}

pb::ActorLedger ActorRunner::Run() {
  auto logger = log::Get("actor");
  logger->info("{} up: {} envs; waiting for the learner's weights", name_, loop_.num_envs());
  const auto joined = Clock::now();
  // Says once, after 10 s, what this actor is still waiting for (a stalled start is visible).
  auto warn_waiting = [&, warned = false](const char* what) mutable {
    if (warned || Clock::now() - joined < 10s) return;
    warned = true;
    logger->warn("{}: {} after 10 s; is it running for {}?", name_, what, where_);
  };
  while (!loop_.has_weights() && !Stopped()) {
    ApplyWeights(200ms);
    warn_waiting("no weights from the learner");
  }
  // Step records and episode reports are volatile: none may be sent before the replay's and
  // the learner's readers are matched.
  while (!topics_.steps->WaitForReaders(1, 200ms) && !Stopped()) {
    warn_waiting("no replay service has matched");
  }
  while (!topics_.episodes->WaitForReaders(1, 200ms) && !Stopped()) {
    warn_waiting("the learner's episode-report reader has not matched");
  }
  pb::ActorLedger ledger;
  ledger.set_first_weights_version(static_cast<int64_t>(loop_.policy_version()));
  ledger.set_first_weights_after_s(std::chrono::duration<double>(Clock::now() - joined).count());
  if (loop_.has_weights()) {
    logger->info("{} acting with policy version {} ({:.2f} s after joining)", name_,
                 ledger.first_weights_version(), ledger.first_weights_after_s());
  }
  while (!Stopped()) {
    // The replay holds the actors back while the learner lags (its rate limiter).
    const auto t0 = Clock::now();
    const bool stepped = Step(accepting_ ? 0ms : 50ms);
    if (!stepped) held_back_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
    PublishStatus();
    CheckBus();
  }
  ledger.set_messages(loop_.messages_published());
  ledger.set_records(loop_.records_published());
  ledger.set_env_steps(loop_.env_steps());
  ledger.set_episodes(loop_.episodes());
  logger->info(
      "{} stopped: {} env steps, {} episodes, {} step records sent, {:.1f} s held back "
      "by the replay{}",
      name_, loop_.env_steps(), loop_.episodes(), loop_.records_published(), held_back_s_,
      rejoins_ > 0 ? fmt::format(", joined the run again {} time(s)", rejoins_) : "");
  return ledger;
}

}  // namespace skysep::actor
