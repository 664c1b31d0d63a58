#include "learner/learner_runner.h"

#include <algorithm>

#include <fmt/format.h>

#include "common/log.h"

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
  for (const auto& e : topics_.episodes->Take(timeout)) loop_->OnEpisode(e.message);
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
      "updates, {:.1f}/s | alpha {:.3g} | policy lag {:.1f} | waiting {:.0f}% | {}",
      final ? "done: " : "", loop_->episodes(), config_.run().episodes(), w, r, in, d,
      loop_->updates(), static_cast<double>(loop_->updates() - updates_at_start_) / elapsed,
      status_.alpha(), status_.policy_lag(), 100 * status_.wait_fraction(),
      final ? "elapsed " + FormatDuration(elapsed)
            : "ETA " + FormatDuration(done > 0 ? elapsed / static_cast<double>(done) *
                                                     static_cast<double>(todo)
                                               : -1));
}

LearnerRunner::Outcome LearnerRunner::Run() {
  auto logger = log::Get("learner");
  loop_->PublishWeights();
  logger->info("learner up: {} episodes to train, weights every {} updates",
               config_.run().episodes(), config_.learner().publish_every_updates());
  Outcome outcome = Outcome::kDone;
  while (!loop_->done()) {
    if (stop_->load()) {
      outcome = Outcome::kStopped;
      break;
    }
    bool told = false;
    for (const auto& m : topics_.control->Take(0ms)) {
      if (m.message.stop()) {
        logger->warn("a stop message from '{}' on the control topic: stopping with a checkpoint",
                     m.sender);
        told = true;
      }
    }
    if (told) {
      outcome = Outcome::kToldToStop;
      break;
    }
    loop_->Step(200ms);
    TakeEpisodes(0ms);
    Report();
  }
  loop_->Checkpoint();
  Report(/*final=*/true);
  return outcome;
}

}  // namespace skysep::learner
