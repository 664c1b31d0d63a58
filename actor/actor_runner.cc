#include "actor/actor_runner.h"

#include <algorithm>

#include <fmt/format.h>

#include "common/error.h"
#include "common/log.h"

namespace skysep::actor {
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

ActorRunner::ActorRunner(const pb::Config& config, uint32_t actor_id, ActorTopics topics,
                         const std::atomic<bool>* stop)
    : name_("actor-" + std::to_string(actor_id)),
      where_(fmt::format("run '{}' on DDS domain {}", config.run().run_id(),
                         config.transport().domain_id())),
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
  s.set_transitions_per_s(static_cast<double>(loop_.env_steps() - status_steps_) * num_aircraft_ / dt);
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
  }
}

bool ActorRunner::Step(std::chrono::milliseconds timeout) {
  ApplyWeights(0ms);
  ReadPermit(timeout);
  if (!accepting_ || !loop_.has_weights()) return false;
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
  // Step records are volatile: none may be sent before the replay's reader is matched.
  while (!topics_.steps->WaitForReaders(1, 200ms) && !Stopped()) {
    warn_waiting("no replay service has matched");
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
  }
  ledger.set_messages(loop_.messages_published());
  ledger.set_records(loop_.records_published());
  ledger.set_env_steps(loop_.env_steps());
  ledger.set_episodes(loop_.episodes());
  logger->info("{} stopped: {} env steps, {} episodes, {} step records sent, {:.1f} s held back "
               "by the replay", name_, loop_.env_steps(), loop_.episodes(),
               loop_.records_published(), held_back_s_);
  return ledger;
}

}  // namespace skysep::actor
