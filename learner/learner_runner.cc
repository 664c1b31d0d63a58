#include "learner/learner_runner.h"

#include <algorithm>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "common/bottleneck.h"
#include "common/error.h"
#include "common/log.h"
#include "learner/episode_log.h"

namespace skysep::learner {
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace {

std::string FormatDuration(double s) {
  if (!(s >= 0) || s > 1e8) return "?";
  const int64_t t = static_cast<int64_t>(s);
  if (t >= 3600) return fmt::format("{}h{:02}m", t / 3600, (t / 60) % 60);
  if (t >= 60) return fmt::format("{}m{:02}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}

}  // namespace

LearnerRunner::LearnerRunner(const pb::Config& config, LearnerLoop* loop, LearnerTopics topics,
                             const std::atomic<bool>* stop)
    : config_(config),
      loop_(loop),
      topics_(topics),
      stop_(stop),
      episodes_at_start_(loop->episodes()),
      updates_at_start_(loop->updates()) {}

void LearnerRunner::TakeEpisodes(std::chrono::milliseconds timeout) {
  for (const auto& e : topics_.episodes->Take(timeout)) {
    CheckEpisodeNumber(e);
    shield_overrides_ += static_cast<double>(e.message.shield_overrides());
    shield_steps_ += e.message.aircraft_hours() * 3600.0 / config_.env().dt_s();
    loop_->OnEpisode(e.message);
  }
}

void LearnerRunner::CheckEpisodeNumber(const Received<pb::EpisodeReport>& e) {
  const uint64_t number = e.message.episode();
  const auto [it, fresh] = next_episode_.try_emplace({e.sender, e.message.env_id()}, 0);
  const uint64_t expected = it->second;
  // Lower: an actor of that name started again (its numbers start again): a new start.
  it->second = number + 1;
  if (fresh || number <= expected) return;
  const auto lost = static_cast<int64_t>(number - expected);
  lost_reports_ += lost;
  if (!lost_said_.insert(e.sender).second) return;
  const std::string what = fmt::format(
      "{} env {} reported episode {} after {}: {} episode report(s) lost on the bus (further "
      "losses are only counted, on the progress line); the episode log lacks them and the run "
      "flies as many episodes more",
      e.sender, e.message.env_id(), number, expected - 1, lost);
  log::Get("learner")->warn("{}", what);
  if (loop_->rank() == 0) {
    try {
      AppendRunEvent(config_.run().out_dir() + "/" + config_.run().run_id(),
                     {loop_->episodes(), "lost-reports", what});
    } catch (const Error& err) {
      log::Get("learner")->warn("cannot record the lost reports in events.csv: {}", err.what());
    }
  }
}

// An actor whose status stops arriving while the run goes on: its match with this learner
// may be lost (its episode reports with it), or it has stopped.
void LearnerRunner::WarnSilentActors(Clock::time_point now) {
  for (const auto& [name, held] : actors_held_) {
    const double silent = std::chrono::duration<double>(now - held.second).count();
    if (silent < 30) {
      if (silent_said_.erase(name) > 0) log::Get("learner")->info("{} is heard again", name);
      continue;
    }
    if (!silent_said_.insert(name).second) continue;
    log::Get("learner")->warn(
        "no status from {} for {:.0f} s: it has stopped, or its DDS match "
        "with this learner is lost (its episode reports with it)",
        name, silent);
  }
}

std::string LearnerRunner::Verdict() {
  if (topics_.replay_status == nullptr || topics_.actor_status == nullptr) return "";
  const auto now = Clock::now();
  for (auto& m : topics_.replay_status->Take(0ms)) {
    replay_ = m.message;
    replay_at_ = now;
  }
  for (auto& m : topics_.actor_status->Take(0ms))
    actors_held_[m.sender] = {m.message.held_fraction(), now};
  WarnSilentActors(now);
  // What has not been heard of for 3 s is not counted (as the monitor's silent processes).
  const auto fresh = [&](Clock::time_point t) { return now - t <= 3s; };
  BottleneckInputs in;
  in.has_learner = true;
  in.learner_wait_fraction = status_.wait_fraction();
  in.has_replay = replay_.has_value() && fresh(replay_at_);
  if (in.has_replay) {
    in.replay_transitions = replay_->transitions();
    in.replay_min_transitions = replay_->min_size_transitions();
  }
  double held = 0;
  for (const auto& [name, h] : actors_held_) {
    if (!fresh(h.second)) continue;
    held += h.first;
    ++in.actors;
  }
  in.actors_held_fraction = in.actors > 0 ? held / in.actors : 0;
  const skysep::Verdict v = JudgeBottleneck(in);
  return v.kind == "unknown" ? "" : " | " + v.kind;
}

void LearnerRunner::Report(bool final) {
  const auto now = Clock::now();
  if (now - last_status_ >= 1s || final) {
    last_status_ = now;
    status_ = loop_->Status();
    topics_.status->Publish(status_);
  }
  if (!final && now - last_log_ < 5s) return;
  last_log_ = now;
  const double since = std::max(1e-9, std::chrono::duration<double>(now - started_).count());
  if (loop_->rank() != 0) {
    log::Get("learner")->info(
        "{}rank {}: {} updates, {:.1f}/s | in collectives {:.0f}% ({:.2f} MB/update) | waiting "
        "for batches {:.0f}%",
        final ? "done: " : "", loop_->rank(), loop_->updates(),
        static_cast<double>(loop_->updates() - updates_at_start_) / since,
        100 * status_.collective_fraction(), status_.collective_bytes_per_update() / 1e6,
        100 * status_.wait_fraction());
    return;
  }
  const auto& h = loop_->history();
  const size_t w = std::min<size_t>(100, h.size());
  double r = 0, in = 0, d = 0;
  for (size_t k = h.size() - w; k < h.size(); ++k) {
    r += h[k].reward / static_cast<double>(w);
    in += h[k].intrusions / static_cast<double>(w);
    d += h[k].drift_deg / static_cast<double>(w);
  }
  const double elapsed = std::max(1e-9, std::chrono::duration<double>(now - started_).count());
  const int64_t done = loop_->episodes() - episodes_at_start_;
  const int64_t todo = config_.run().episodes() - loop_->episodes();
  log::Get("learner")->info(
      "{}episode {}/{} | last {}: reward {:.2f}, intrusions {:.2f}, drift {:.1f} deg | {} "
      "updates, {:.1f}/s | alpha {:.3g} | policy lag {:.1f} | waiting {:.0f}%{}{}{} | {}",
      final ? "done: " : "", loop_->episodes(), config_.run().episodes(), w, r, in, d,
      loop_->updates(), static_cast<double>(loop_->updates() - updates_at_start_) / elapsed,
      status_.alpha(), status_.policy_lag(), 100 * status_.wait_fraction(), Verdict(),
      lost_reports_ > 0 ? fmt::format(" | {} episode reports lost", lost_reports_) : "",
      config_.actor().shield_horizon_s() > 0 && shield_steps_ > 0
          ? fmt::format(" | shield {:.1f}% of aircraft-steps",
                        100 * shield_overrides_ / shield_steps_)
          : "",
      final ? "elapsed " + FormatDuration(elapsed)
            : "ETA " + FormatDuration(done > 0 ? elapsed / static_cast<double>(done) *
                                                     static_cast<double>(todo)
                                               : -1));
}

LearnerRunner::Outcome LearnerRunner::Run() {
  auto logger = log::Get("learner");
  loop_->PublishWeights();
  if (loop_->rank() == 0) {
    logger->info("learner up: {} episodes to train, weights every {} updates",
                 config_.run().episodes(), config_.learner().publish_every_updates());
  }
  try {
    while (true) {
      StopVote vote = StopVote::kNone;
      if (loop_->rank() == 0 && loop_->done()) vote = StopVote::kDone;
      if (stop_->load()) vote = StopVote::kStopRequested;
      for (const auto& m : topics_.control->Take(0ms)) {
        if (m.message.stop()) {
          logger->warn("a stop message from '{}' on the control topic: stopping with a checkpoint",
                       m.sender);
          vote = StopVote::kToldToStop;
        }
      }
      if (loop_->Step(200ms, vote) == LearnerLoop::StepResult::kStop) break;
      if (topics_.episodes != nullptr) TakeEpisodes(0ms);
      Report();
    }
  } catch (const Error& e) {
    Collective* group = loop_->collective();
    if (e.code() != ErrorCode::kUnavailable || group == nullptr) throw;
    const std::vector<int> lost = group->LostRanks(3s);
    std::string what = fmt::format(
        "the learner group lost {} ({})",
        lost.empty() ? std::string("a rank") : fmt::format("rank {}", fmt::join(lost, ", rank ")),
        e.what());
    if (loop_->rank() == 0) {
      loop_->Checkpoint();
      what += fmt::format(
          "; checkpoint written at update {} in {} (--resume continues, with any "
          "learner.num_learners)",
          loop_->updates(), config_.run().out_dir() + "/" + config_.run().run_id());
    }
    throw Error(ErrorCode::kUnavailable, what);
  }
  Outcome outcome = Outcome::kStopped;
  const auto& votes = loop_->votes();
  std::vector<std::string> why;
  for (size_t r = 0; r < votes.size(); ++r) {
    if (votes[r] == StopVote::kDone) outcome = Outcome::kDone;
    if (votes[r] == StopVote::kToldToStop && outcome != Outcome::kDone)
      outcome = Outcome::kToldToStop;
    if (votes.size() > 1 && votes[r] != StopVote::kNone) {
      why.push_back(fmt::format("rank {} {}", r,
                                votes[r] == StopVote::kDone         ? "logged the run's episodes"
                                : votes[r] == StopVote::kToldToStop ? "was told to stop"
                                                                    : "was asked to stop"));
    }
  }
  if (!why.empty()) logger->info("the learner group stops: {}", fmt::join(why, "; "));
  loop_->Checkpoint();
  Report(/*final=*/true);
  if (topics_.stop_out) {
    pb::RunControl stop;
    stop.set_stop(true);
    topics_.stop_out->Publish(stop);
    // The stop must reach everyone before the writer goes (a late joiner still gets it while
    // the writer lives: the topic keeps its last sample).
    if (!topics_.stop_out->WaitForAcks(5s)) {
      logger->warn("the stop message was not acknowledged by every process within 5 s");
    }
    std::this_thread::sleep_for(200ms);
  }
  return outcome;
}

}  // namespace skysep::learner
