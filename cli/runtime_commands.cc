// The distributed runtime's processes (replay, learner, actor) and `train --transport dds`,
// which starts them all on this machine. The only place that wires components to DDS.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <google/protobuf/text_format.h>

#include "actor/actor_loop.h"
#include "cli/commands.h"
#include "cli/security.h"
#include "common/checkpoint_file.h"
#include "common/config.h"
#include "common/dds_transport.h"
#include "common/error.h"
#include "common/log.h"
#include "common/topics.h"
#include "common/wire_checks.h"
#include "common/torch_runtime.h"
#include "learner/checkpoint.h"
#include "learner/learner_loop.h"
#include "proto/status.pb.h"
#include "replay/replay_config.h"
#include "replay/service.h"
#include "replay/table_file.h"

namespace skysep::cli {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// Set by the first SIGINT/SIGTERM or by the learner's stop message; a second signal exits at
// once (a stop message does not count, so a replay saving its table survives one SIGTERM).
std::atomic<bool> g_stop{false};
std::atomic<int> g_signals{0};
extern "C" void OnStopSignal(int) {
  if (g_signals.fetch_add(1) > 0) std::_Exit(130);
  g_stop = true;
}
// SIGHUP: the process that started this one died (PR_SET_PDEATHSIG, sent again as each of
// its threads exits) or the terminal closed; stops like the first SIGTERM, however often.
extern "C" void OnParentGone(int) { g_stop = true; }
void InstallStopHandlers() {
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
  std::signal(SIGHUP, OnParentGone);
}

std::string RunDir(const pb::Config& c) { return c.run().out_dir() + "/" + c.run().run_id(); }

// Writes `m` as protobuf text to the run directory (the ledgers a run leaves for audits).
void WriteLedger(const pb::Config& c, const std::string& name, const google::protobuf::Message& m) {
  std::filesystem::create_directories(RunDir(c));
  std::string text;
  google::protobuf::TextFormat::PrintToString(m, &text);
  WriteFileAtomic(RunDir(c) + "/" + name, text);
}

// The largest sample of the run: a sampled batch of learner.batch_size transitions (two records
// of every aircraft each) with room to spare, or the default limit, whichever is larger.
size_t MaxSampleBytes(const pb::Config& c) {
  const size_t per_record = 64 + size_t{4} * (wire::kStateFloats + 3) * c.env().num_aircraft();
  return std::max(dds::kDefaultMaxSampleBytes,
                  4 * per_record * static_cast<size_t>(c.learner().batch_size()));
}

// This process's participant in the run, as `role` (its DDS Security identity).
std::unique_ptr<dds::Participant> JoinRun(const pb::Config& c, const std::string& role) {
  return std::make_unique<dds::Participant>(c.transport().domain_id(),
                                            c.transport().dds_config_file(), MaxSampleBytes(c),
                                            RunCredentials(c, c.run().run_id(), role));
}

// A topic's content check from a wire_checks function (common/wire_checks.h).
template <class M>
dds::Validator<M> Check(std::string (*check)(const M&, std::string_view)) {
  return [check](const M& m, std::string_view sender) { return check(m, sender); };
}
template <class M>
dds::Validator<M> Check(std::string (*check)(const M&, std::string_view, const wire::RunLimits&),
                        const pb::Config& c) {
  return [check, l = wire::RunLimitsFor(c)](const M& m, std::string_view sender) {
    return check(m, sender, l);
  };
}

// The run's control topic, as every process reads it: only the learner's messages count.
std::unique_ptr<dds::DdsSubscriber<pb::RunControl>> ControlReader(const dds::Participant& p,
                                                                   const pb::Config& c) {
  return std::make_unique<dds::DdsSubscriber<pb::RunControl>>(
      p, topics::kControl, dds::TopicKind::kLatest, c.run().run_id(), dds::kSmallMessages,
      Check(&wire::CheckRunControl));
}

// True once the learner has said stop (or a signal came).
bool Stopped(dds::DdsSubscriber<pb::RunControl>& control) {
  for (const auto& m : control.Take(0ms)) {
    if (m.message.stop()) g_stop = true;
  }
  return g_stop.load();
}

// Retries a publish the bus refused (a reader that stays full for 60 s) until it goes through
// or the run stops, so that no record is dropped on the sending side.
template <class M>
class RetryingPublisher : public Publisher<M> {
 public:
  explicit RetryingPublisher(Publisher<M>* inner) : inner_(inner) {}
  void Publish(const M& m) override {
    while (true) {
      try {
        inner_->Publish(m);
        return;
      } catch (const Error& e) {
        if (g_stop.load()) throw;
        log::Get("actor")->warn("publish refused ({}); retrying", e.what());
      }
    }
  }

 private:
  Publisher<M>* inner_;
};

// Batches from the replay service: requests published ahead (prefetch) and answers matched by
// request id.
class DdsBatchSource : public learner::BatchSource {
 public:
  DdsBatchSource(const dds::Participant& p, const pb::Config& c, int prefetch)
      : requests_(p, topics::kBatchRequests, dds::TopicKind::kData, c.run().run_id(), "learner"),
        batches_(p, topics::kBatches, dds::TopicKind::kData, c.run().run_id(),
                 dds::TopicLimits{1, p.max_sample_bytes()}, Check(&wire::CheckSampledBatch, c)),
        config_(c),
        prefetch_(prefetch) {}
  std::optional<pb::SampledBatch> Next(std::chrono::milliseconds timeout) override {
    // Requests are volatile: send none before the replay service is matched, and send again
    // when answers stop coming (a request or a batch lost to a restart); surplus batches are
    // simply used.
    if (!requests_.writer().WaitForReaders(1, timeout)) {
      if (!warned_unmatched_ && Clock::now() - created_ > 10s) {
        warned_unmatched_ = true;
        log::Get("learner")->warn("no replay service has matched after 10 s; is one running for "
                                  "run '{}' on DDS domain {}?", config_.run().run_id(),
                                  config_.transport().domain_id());
      }
      return std::nullopt;
    }
    if (!outstanding_.empty() && Clock::now() - last_answer_ > 5s) {
      log::Get("learner")->warn("no batch for 5 s; requesting again");
      outstanding_.clear();
      last_answer_ = Clock::now();
    }
    while (static_cast<int>(outstanding_.size()) < prefetch_) {
      pb::BatchRequest r;
      r.set_schema_version(1);
      r.set_request_id(++next_id_);
      r.set_batch_mode(config_.learner().batch_mode());
      r.set_batch_size(config_.learner().batch_size());
      requests_.Publish(r);
      outstanding_.insert(r.request_id());
      log::Get("learner")->debug("requested batch {}", r.request_id());
    }
    const auto deadline = Clock::now() + timeout;
    while (ready_.empty() && Clock::now() < deadline) {
      for (auto& b : batches_.Take(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()))) {
        // Only answers to this learner's requests, as asked: a batch nobody asked for is
        // dropped (one answer per request; requests given up after 5 s may still be answered).
        const pb::SampledBatch& m = b.message;
        const bool asked = m.request_id() >= 1 && m.request_id() <= next_id_ &&
                           answered_.insert(m.request_id()).second;
        if (!asked || m.batch_mode() != config_.learner().batch_mode() ||
            m.states_size() != config_.learner().batch_size()) {
          if (unsolicited_++ == 0) {
            log::Get("learner")->warn(
                "dropped a batch from '{}' that answers no request of this learner (request {}, "
                "{} transitions, mode {}); further ones are only counted", b.sender,
                m.request_id(), m.states_size(), m.batch_mode());
          }
          continue;
        }
        outstanding_.erase(m.request_id());
        ready_.push_back(std::move(b.message));
        last_answer_ = Clock::now();
      }
    }
    if (ready_.empty()) return std::nullopt;
    pb::SampledBatch b = std::move(ready_.front());
    ready_.pop_front();
    return b;
  }

 private:
  dds::DdsPublisher<pb::BatchRequest> requests_;
  dds::DdsSubscriber<pb::SampledBatch> batches_;
  pb::Config config_;
  int prefetch_;
  std::set<uint64_t> outstanding_;
  std::set<uint64_t> answered_;
  int64_t unsolicited_ = 0;
  uint64_t next_id_ = 0;
  Clock::time_point last_answer_ = Clock::now();
  const Clock::time_point created_ = Clock::now();
  bool warned_unmatched_ = false;
  std::deque<pb::SampledBatch> ready_;
};

int RunReplay(const pb::Config& c, bool resume, bool accept_older_table) {
  auto logger = log::Get("replay");
  auto p = JoinRun(c, "replay");
  const std::string run = c.run().run_id();
  dds::DdsSubscriber<pb::StepBatch> steps(*p, topics::kSteps, dds::TopicKind::kData, run,
                                          dds::TopicLimits{1, p->max_sample_bytes()},
                                          Check(&wire::CheckStepBatch, c));
  dds::DdsSubscriber<pb::BatchRequest> requests(*p, topics::kBatchRequests, dds::TopicKind::kData,
                                                run, dds::kSmallMessages,
                                                Check(&wire::CheckBatchRequest, c));
  dds::DdsPublisher<pb::SampledBatch> batches(*p, topics::kBatches, dds::TopicKind::kData, run, "replay");
  dds::DdsPublisher<pb::ReplayStatus> status(*p, topics::kReplayStatus, dds::TopicKind::kStatus, run, "replay");
  auto control = ControlReader(*p, c);
  dds::DdsPublisher<pb::InsertPermit> permit(*p, topics::kPermit, dds::TopicKind::kLatest, run, "replay");
  pb::ReplayConfig rc = c.replay();
  rc.set_samples_per_insert(replay::EffectiveSamplesPerInsert(c));
  replay::ReplayService service(rc, wire::RunLimitsFor(c).record,
                                c.run().seed() ^ 0x7e7e7e7e7e7e7e7eULL);
  // The table is saved every replay.snapshot_every_s and when the service stops, and restored
  // by --resume. A save cut short (SIGKILL) leaves its temporary and the previous table.
  const std::string table_path = RunDir(c) + "/" + replay::kTableFile;
  if (std::filesystem::exists(table_path + ".tmp")) {
    logger->warn("removed {}.tmp, the remains of a save that was cut short; {}", table_path,
                 std::filesystem::exists(table_path) ? "the table saved before it is intact"
                                                     : "there is no earlier table");
    std::filesystem::remove(table_path + ".tmp");
  }
  const std::string checkpoint = RunDir(c) + "/" + learner::kCheckpointFile;
  if (resume && std::filesystem::exists(table_path) && std::filesystem::exists(checkpoint) &&
      std::filesystem::last_write_time(table_path) < std::filesystem::last_write_time(checkpoint)) {
    // A clean stop saves the table after the learner's last checkpoint; an older table lacks
    // the transitions the learner had trained on by then.
    if (!accept_older_table) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("--resume: the replay table {} was saved before the checkpoint {} "
                              "(the replay's last save, a snapshot or the one at its stop, came "
                              "before the learner's last checkpoint: the replay was killed or its "
                              "save failed), so it lacks the latest transitions; pass "
                              "--accept-older-table to go on with it, or delete it to refill the "
                              "table from scratch", table_path, checkpoint));
    }
    logger->warn("restoring a replay table older than the checkpoint (--accept-older-table): it "
                 "lacks the transitions between its save and the checkpoint");
  }
  if (resume && std::filesystem::exists(table_path)) {
    const auto t0 = Clock::now();
    const int64_t restored = service.Restore(table_path);
    logger->info("replay table restored: {} transitions from {} in {:.1f} s", restored, table_path,
                 std::chrono::duration<double>(Clock::now() - t0).count());
  } else if (resume) {
    logger->warn("no replay table in {}; the learner waits until {} transitions arrive",
                 RunDir(c), rc.min_size_transitions());
  }
  logger->info("replay service up: capacity {} transitions, samples per insert {:.3g}, min size {}",
               rc.capacity_transitions(), rc.samples_per_insert(), rc.min_size_transitions());
  std::thread server([&] {
    while (!g_stop.load()) {
      for (const auto& req : requests.Take(100ms)) {
        logger->debug("batch request {} arrived", req.message.request_id());
        std::optional<pb::SampledBatch> b;
        while (!b && !g_stop.load()) {
          b = service.Sample(static_cast<pb::BatchMode>(req.message.batch_mode()),
                             req.message.batch_size(), 500ms);
          if (!b) logger->debug("batch request {} waits for data", req.message.request_id());
        }
        if (!b) break;
        b->set_request_id(req.message.request_id());
        batches.writer().WaitForReaders(1, 2s);  // discovery of the requester may lag
        batches.Publish(*b);
        logger->debug("served batch request {} ({} transitions)", req.message.request_id(),
                      b->states_size());
      }
    }
  });
  auto last_status = Clock::now(), last_permit = Clock::now();
  // One actor step of every env: the unit the actors' permission is judged by.
  const int64_t step_transitions = int64_t{c.actor().num_envs()} * c.env().num_aircraft();
  bool accepting = true;
  const auto send_permit = [&] {
    pb::InsertPermit m;
    m.set_schema_version(1);
    m.set_accepting(accepting);
    m.set_inserted_transitions(service.Transitions());
    permit.Publish(m);
    last_permit = Clock::now();
  };
  send_permit();
  std::map<std::string, pb::SenderLedger> ledger;
  const auto insert = [&](const Received<pb::StepBatch>& b) {
    const int stored = service.InsertNow(b.message);
    pb::SenderLedger& l = ledger[b.sender];
    l.set_records(l.records() + stored);
    l.set_rejected_records(l.rejected_records() + b.message.records_size() - stored);
  };
  // Saves the table; false (logged) when it could not.
  const auto save_table = [&](const char* why) {
    try {
      const auto t0 = Clock::now();
      service.Save(table_path);
      logger->info("replay table saved ({}): {} ({:.0f} MB, {:.1f} s)", why, table_path,
                   static_cast<double>(std::filesystem::file_size(table_path)) / 1e6,
                   std::chrono::duration<double>(Clock::now() - t0).count());
      return true;
    } catch (const Error& e) {
      // The previous table (if any) is left as it was.
      logger->error("replay table not saved ({}): {}; a resume would restore an older table or "
                    "none", why, e.what());
      return false;
    }
  };
  const auto snapshot_every = std::chrono::duration<double>(c.replay().snapshot_every_s());
  auto last_snapshot = Clock::now();
  while (!Stopped(*control)) {
    if (snapshot_every.count() > 0 && Clock::now() - last_snapshot >= snapshot_every) {
      save_table("snapshot");
      last_snapshot = Clock::now();
    }
    for (const auto& b : steps.Take(20ms)) insert(b);
    const bool now = service.Accepting(step_transitions);
    if (now != accepting || Clock::now() - last_permit >= 1s) {
      accepting = now;
      send_permit();
    }
    if (Clock::now() - last_status >= 1s) {
      last_status = Clock::now();
      pb::ReplayStatus s = service.Status();
      s.set_dropped_records(s.dropped_records() + steps.stats().dropped());
      status.Publish(s);
      logger->debug("{} transitions, {:.0f} inserts/s, {:.0f} samples/s", s.transitions(),
                    s.inserts_per_s(), s.samples_per_s());
    }
  }
  service.Cancel();
  server.join();
  // Records still on their way when the stop came: take them until the topic is quiet for 1 s
  // (at most 10 s: an actor that missed the stop would keep it busy).
  const auto drain_end = Clock::now() + 10s;
  for (auto quiet_since = Clock::now(); Clock::now() - quiet_since < 1s;) {
    if (Clock::now() > drain_end) {
      logger->warn("step records still arriving 10 s after the stop; saving without the rest");
      break;
    }
    const auto got = steps.Take(100ms);
    for (const auto& b : got) insert(b);
    if (!got.empty()) quiet_since = Clock::now();
  }
  pb::ReplayLedger out;
  for (const auto& [sender, st] : steps.senders()) {
    pb::SenderLedger& l = ledger[sender];
    l.set_messages(st.messages);
    l.set_gaps(st.gaps);
    l.set_duplicates(st.duplicates);
  }
  for (auto& [sender, l] : ledger) {
    l.set_sender(sender);
    *out.add_senders() = l;
  }
  out.set_transitions_inserted(service.InsertedTransitions());
  out.set_dropped_messages(steps.stats().dropped());
  WriteLedger(c, "replay_ledger.txtpb", out);
  if (!save_table("for a resume")) return 1;
  const pb::ReplayStatus s = service.Status();
  logger->info("replay service stopped: {} transitions held, {} bad records dropped, {} gaps",
               s.transitions(), s.dropped_records() + steps.stats().dropped(), steps.stats().gaps);
  return 0;
}

int RunLearner(const pb::Config& c, bool resume) {
  auto logger = log::Get("learner");
  auto p = JoinRun(c, "learner");
  const std::string run = c.run().run_id();
  dds::DdsPublisher<pb::Weights> weights(*p, topics::kWeights, dds::TopicKind::kLatest, run, "learner");
  dds::DdsPublisher<pb::RunControl> control(*p, topics::kControl, dds::TopicKind::kLatest, run, "learner");
  dds::DdsPublisher<pb::LearnerStatus> status(*p, topics::kLearnerStatus, dds::TopicKind::kStatus, run, "learner");
  dds::DdsSubscriber<pb::EpisodeReport> episodes(*p, topics::kEpisodes, dds::TopicKind::kData,
                                                 run, dds::kSmallMessages,
                                                 Check(&wire::CheckEpisodeReport, c));
  // Stop (with a checkpoint) when the run's learner says so: a stop this process sent in an
  // earlier life, or one from an operator's tool speaking as the learner.
  auto stop_reader = ControlReader(*p, c);
  DdsBatchSource source(*p, c, /*prefetch=*/2);
  learner::LearnerLoop loop(c, RunDir(c), resume, &source, &weights);
  loop.PublishWeights();
  logger->info("learner up: {} episodes to train, weights every {} updates",
               c.run().episodes(), c.learner().publish_every_updates());
  auto last_status = Clock::now(), last_log = Clock::now();
  bool told_to_stop = false;
  while (!loop.done() && !g_stop.load()) {
    for (const auto& m : stop_reader->Take(0ms)) {
      if (m.message.stop() && !told_to_stop) {
        told_to_stop = true;
        logger->warn("a stop message from '{}' on the control topic: stopping with a checkpoint",
                     m.sender);
      }
    }
    if (told_to_stop) break;
    loop.Step(200ms);
    for (const auto& e : episodes.Take(0ms)) loop.OnEpisode(e.message);
    if (Clock::now() - last_status >= 1s) {
      last_status = Clock::now();
      const pb::LearnerStatus s = loop.Status();
      status.Publish(s);
      if (Clock::now() - last_log >= 5s) {
        last_log = Clock::now();
        const auto& h = loop.history();
        const size_t w = std::min<size_t>(100, h.size());
        double r = 0, in = 0;
        for (size_t k = h.size() - w; k < h.size(); ++k) {
          r += h[k].reward / static_cast<double>(w);
          in += h[k].intrusions / static_cast<double>(w);
        }
        logger->info("episode {}/{} | last {}: reward {:.2f}, intrusions {:.2f} | {} updates, "
                     "{:.1f}/s | alpha {:.3g} | policy lag {:.1f} | waiting {:.0f}%",
                     loop.episodes(), c.run().episodes(), w, r, in, s.updates(),
                     s.updates_per_s(), s.alpha(), s.policy_lag(), 100 * s.wait_fraction());
      }
    }
  }
  loop.Checkpoint();
  pb::RunControl stop;
  stop.set_schema_version(1);
  stop.set_stop(true);
  control.Publish(stop);
  logger->info("learner {}: {} episodes, {} updates; outputs in {}",
               loop.done() ? "done" : "stopped early (checkpoint written)", loop.episodes(),
               loop.updates(), RunDir(c));
  // The stop must reach everyone before the writer goes (a late joiner still gets it while
  // the writer lives: the topic keeps its last sample).
  if (!control.writer().WaitForAcks(5s)) {
    logger->warn("the stop message was not acknowledged by every process within 5 s");
  }
  std::this_thread::sleep_for(200ms);
  return (g_stop.load() || told_to_stop) && !loop.done() ? 130 : 0;
}

int RunActor(const pb::Config& c, uint32_t actor_id) {
  auto logger = log::Get("actor");
  auto p = JoinRun(c, "actor");
  const std::string run = c.run().run_id();
  const std::string me = "actor-" + std::to_string(actor_id);
  dds::DdsPublisher<pb::StepBatch> steps_dds(*p, topics::kSteps, dds::TopicKind::kData, run, me);
  dds::DdsPublisher<pb::EpisodeReport> episodes_dds(*p, topics::kEpisodes, dds::TopicKind::kData, run, me);
  RetryingPublisher<pb::StepBatch> steps(&steps_dds);
  RetryingPublisher<pb::EpisodeReport> episodes(&episodes_dds);
  dds::DdsSubscriber<pb::Weights> weights(*p, topics::kWeights, dds::TopicKind::kLatest, run,
                                          dds::TopicLimits{1, p->max_sample_bytes()},
                                          Check(&wire::CheckWeights));
  auto control = ControlReader(*p, c);
  dds::DdsSubscriber<pb::InsertPermit> permit(*p, topics::kPermit, dds::TopicKind::kLatest, run,
                                              dds::kSmallMessages, Check(&wire::CheckInsertPermit));
  actor::ActorLoop loop(c, actor_id, &steps, &episodes);
  // Step records are volatile: none may be sent before the replay's reader is matched. The
  // replay's first permit says it is up; the writer match says this actor's records reach it.
  bool accepting = false;
  double waited_s = 0;
  const auto read_permit = [&](std::chrono::milliseconds timeout) {
    for (const auto& m : permit.Take(timeout)) accepting = m.message.accepting();
  };
  const auto apply = [&](std::chrono::milliseconds timeout) {
    for (const auto& w : weights.Take(timeout)) {
      try {
        loop.ApplyWeights(w.message);
      } catch (const Error& e) {
        logger->warn("ignored weights version {}: {}", w.message.version(), e.what());
      }
    }
  };
  logger->info("{} up: {} envs; waiting for the learner's weights", me, c.actor().num_envs());
  const auto joined = Clock::now();
  // Says once, after 10 s, what this actor is still waiting for (a stalled start is visible).
  auto warn_waiting = [&, warned = false](const char* what) mutable {
    if (warned || Clock::now() - joined < 10s) return;
    warned = true;
    logger->warn("{}: {} after 10 s; is it running for run '{}' on DDS domain {}?", me, what, run,
                 c.transport().domain_id());
  };
  while (!loop.has_weights() && !Stopped(*control)) {
    apply(200ms);
    warn_waiting("no weights from the learner");
  }
  while (!steps_dds.writer().WaitForReaders(1, 200ms) && !Stopped(*control)) {
    warn_waiting("no replay service has matched");
  }
  pb::ActorLedger ledger;
  ledger.set_actor_id(actor_id);
  ledger.set_first_weights_version(static_cast<int64_t>(loop.policy_version()));
  ledger.set_first_weights_after_s(std::chrono::duration<double>(Clock::now() - joined).count());
  if (loop.has_weights()) {
    logger->info("{} acting with policy version {} ({:.2f} s after joining)", me,
                 ledger.first_weights_version(), ledger.first_weights_after_s());
  }
  while (!Stopped(*control)) {
    apply(0ms);
    read_permit(0ms);
    // The replay holds the actors back while the learner lags (its rate limiter).
    const auto t0 = Clock::now();
    while (!accepting && !Stopped(*control)) read_permit(50ms);
    waited_s += std::chrono::duration<double>(Clock::now() - t0).count();
    if (g_stop.load()) break;
    loop.Step();
  }
  ledger.set_messages(loop.messages_published());
  ledger.set_records(loop.records_published());
  ledger.set_env_steps(loop.env_steps());
  ledger.set_episodes(loop.episodes());
  WriteLedger(c, me + "_ledger.txtpb", ledger);
  logger->info("{} stopped: {} env steps, {} episodes, {} step records sent, {:.1f} s held back "
               "by the replay", me, loop.env_steps(), loop.episodes(), loop.records_published(),
               waited_s);
  return 0;
}

// Starts `skysep <args>` as a child process. The argument vector is built before fork: the
// child makes system calls only (a forked child of a threaded process may not allocate).
pid_t Spawn(const std::vector<std::string>& args) {
  static char self[] = "/proc/self/exe";
  std::vector<char*> argv;
  argv.push_back(self);
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw Error(ErrorCode::kUnavailable, "cannot start a process: fork failed");
  if (pid == 0) {
    // Stop (SIGHUP) when the starting process dies, instead of waiting for it forever.
    prctl(PR_SET_PDEATHSIG, SIGHUP);
    if (getppid() != parent) _exit(1);
    execv(self, argv.data());
    _exit(127);
  }
  return pid;
}

// "exit status N" or "signal N (name)", for a waitpid status.
std::string DescribeExit(int status) {
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return fmt::format("signal {} ({})", sig, strsignal(sig));
  }
  return fmt::format("exit status {}", WIFEXITED(status) ? WEXITSTATUS(status) : -1);
}

std::atomic<bool> g_orchestrator_interrupted{false};
extern "C" void OnOrchestratorSignal(int) { g_orchestrator_interrupted = true; }

struct ProcessFlags {
  uint32_t actor_id = 0;
  bool resume = false;
  bool accept_older_table = false;
};

}  // namespace

int TrainOverDds(const pb::Config& config, const CommonOptions& common, int actors, bool resume,
                 bool accept_older_table) {
  auto logger = log::Get("train");
  const std::string run_dir = RunDir(config);
  std::filesystem::create_directories(run_dir);
  const std::string cfg = run_dir + "/config.txtpb";
  SaveConfig(config, cfg);
  const std::vector<std::string> base = {"--config", cfg, "--log-level", common.log_level};
  const auto args = [&](std::vector<std::string> a, bool with_resume) {
    a.insert(a.end(), base.begin(), base.end());
    if (with_resume) a.push_back("--resume");
    return a;
  };
  const auto actor_args = [&](int id) {
    return args({"actor", "--actor-id", std::to_string(id)}, false);
  };
  struct Child {
    std::string name;
    pid_t pid;
    bool running = true;
    int status = 0;  // waitpid's, once it has ended
  };
  // Ctrl-C reaches the children themselves (same process group); here it only marks the run
  // as interrupted, so that children stopping for it are not taken for failures.
  g_orchestrator_interrupted = false;
  std::signal(SIGINT, OnOrchestratorSignal);
  std::signal(SIGTERM, OnOrchestratorSignal);
  std::vector<Child> others;
  std::vector<std::string> replay_args = {"replay"};
  if (resume && accept_older_table) replay_args.push_back("--accept-older-table");
  others.push_back({"replay", Spawn(args(replay_args, resume))});
  const pid_t learner_pid = Spawn(args({"learner"}, resume));
  for (int i = 0; i < actors; ++i) others.push_back({"actor-" + std::to_string(i), Spawn(actor_args(i))});
  logger->info("started replay, learner and {} actor(s) on DDS domain {} (run '{}')", actors,
               config.transport().domain_id(), config.run().run_id());

  // Until the learner ends: an actor that dies is replaced by a new one (new id, so ledgers stay
  // apart), up to kMaxActorRestarts; a dead replay, or too many actor deaths, stops the run
  // (the learner checkpoints on SIGTERM), since the learner would otherwise wait forever.
  constexpr int kMaxActorRestarts = 3;
  int restarts = 0;
  int next_actor_id = actors;
  std::string failure;
  int status = 0;
  bool learner_hung = false;
  std::optional<Clock::time_point> others_gone_at;
  const auto running = [&](const Child& c) { return c.running; };
  while (waitpid(learner_pid, &status, WNOHANG) == 0) {
    for (size_t k = 0; k < others.size(); ++k) {
      Child& c = others[k];
      int st = 0;
      if (!c.running || waitpid(c.pid, &st, WNOHANG) != c.pid) continue;
      c.running = false;
      c.status = st;
      // Exit status 0 only follows a stop (the learner's or a signal).
      if (g_orchestrator_interrupted.load() || !failure.empty() || (WIFEXITED(st) && WEXITSTATUS(st) == 0)) continue;
      const bool is_actor = c.name != "replay";
      if (is_actor && restarts < kMaxActorRestarts) {
        ++restarts;
        const std::string name = "actor-" + std::to_string(next_actor_id);
        logger->warn("{} exited before the run ended ({}); starting {} in its place (restart {} "
                     "of {})", c.name, DescribeExit(st), name, restarts, kMaxActorRestarts);
        others.push_back({name, Spawn(actor_args(next_actor_id++))});
        continue;
      }
      failure = fmt::format("{} exited before the run ended ({}){}", c.name, DescribeExit(st),
                            is_actor ? fmt::format(" after {} actor restarts", restarts) : "");
      logger->error("run '{}': {}; stopping the learner (it writes a checkpoint)",
                    config.run().run_id(), failure);
      kill(learner_pid, SIGTERM);
    }
    // Everyone else has stopped, so the learner has nothing left to do but exit.
    if (std::none_of(others.begin(), others.end(), running)) {
      if (!others_gone_at) others_gone_at = Clock::now();
      if (Clock::now() - *others_gone_at > 60s) {
        logger->error("the learner did not exit within 60 s of the other processes; killed");
        kill(learner_pid, SIGKILL);
        waitpid(learner_pid, &status, 0);
        learner_hung = true;
        break;
      }
    }
    std::this_thread::sleep_for(50ms);
  }
  // After the learner's stop the others end by themselves. Actors still running after
  // 10 s get SIGTERM, and SIGKILL 5 s later. The replay is signalled only when no actor is left
  // (it takes the records in flight, then saves its table: 18 s for a full one) and is killed
  // only 120 s after that.
  const auto stop_children = [&](bool actors_now, std::chrono::seconds grace,
                                 std::chrono::seconds kill_after) {
    const auto term_at = Clock::now() + grace, kill_at = term_at + kill_after;
    bool termed = false;
    while (true) {
      bool left = false;
      for (Child& c : others) {
        if (!c.running || (c.name == "replay") == actors_now) continue;
        int st = 0;
        if (waitpid(c.pid, &st, WNOHANG) == c.pid) {
          c.running = false;
          c.status = st;
        } else if (Clock::now() > kill_at) {
          logger->warn("{} did not stop after SIGTERM; killed", c.name);
          kill(c.pid, SIGKILL);
          waitpid(c.pid, &st, 0);
          c.running = false;
          c.status = st;
        } else {
          left = true;
          if (!termed && Clock::now() > term_at) kill(c.pid, SIGTERM);
        }
      }
      if (!left) return;
      if (Clock::now() > term_at) termed = true;
      std::this_thread::sleep_for(50ms);
    }
  };
  // A learner that failed (not 0, not 130) may have sent no stop: signal at once.
  const bool stop_sent = WIFEXITED(status) && (WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == 130);
  const std::chrono::seconds grace = stop_sent ? 10s : 0s;
  stop_children(/*actors_now=*/true, grace, 5s);
  stop_children(/*actors_now=*/false, grace, 120s);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  // The replay's last act is saving its table: a failed or cut-short save is a failed run
  // (a resume would restore an older table), whatever the learner did.
  if (failure.empty()) {
    for (const Child& c : others) {
      if (c.name == "replay" && !(WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0)) {
        failure = fmt::format("the replay service ended with {} after the run, so its table in {} "
                              "is not this run's latest (see its log above)",
                              DescribeExit(c.status), run_dir);
      }
    }
  }
  if (!failure.empty() || learner_hung) {
    logger->error("run '{}' failed: {}; outputs in {}", config.run().run_id(),
                  learner_hung ? "the learner hung after the run" : failure, run_dir);
    return 1;
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    logger->error("run '{}': the learner was killed by {}{}; outputs in {}", config.run().run_id(),
                  DescribeExit(status),
                  sig == SIGKILL ? ", e.g. by the kernel's out-of-memory killer (see dmesg)" : "",
                  run_dir);
    return 1;
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
  logger->info("run '{}' finished (learner exit status {}); outputs in {}", config.run().run_id(),
               code, run_dir);
  return code;
}

void AddRuntimeCommands(CLI::App* app, CommandContext* ctx) {
  {
    CLI::App* cmd = app->add_subcommand("replay", "Run the replay-buffer service");
    auto common = AddCommonOptions(cmd);
    auto f = std::make_shared<ProcessFlags>();
    cmd->add_flag("--resume", f->resume,
                  std::string("Restore the run's replay table (") + replay::kTableFile +
                      ", saved when the service stops)");
    cmd->add_flag("--accept-older-table", f->accept_older_table,
                  "With --resume: restore a table saved before the checkpoint (warned)");
    cmd->callback([ctx, common, f] {
      ctx->action = [common, f] {
        const pb::Config c = Prepare(*common, {}, false);
        InstallStopHandlers();
        return RunReplay(c, f->resume, f->accept_older_table);
      };
    });
  }
  {
    CLI::App* cmd = app->add_subcommand("learner", "Run the SAC learner process");
    auto common = AddCommonOptions(cmd);
    auto f = std::make_shared<ProcessFlags>();
    cmd->add_flag("--resume", f->resume, "Continue from the run's checkpoint");
    cmd->callback([ctx, common, f] {
      ctx->action = [common, f] {
        const pb::Config c = Prepare(*common, {}, true);
        InstallStopHandlers();
        return RunLearner(c, f->resume);
      };
    });
  }
  {
    CLI::App* cmd = app->add_subcommand("actor", "Run an actor process: step scenarios, publish transitions");
    auto common = AddCommonOptions(cmd);
    auto f = std::make_shared<ProcessFlags>();
    cmd->add_option("--actor-id", f->actor_id, "This actor's id, unique in the run")
        ->check(CLI::Range(0, 100000));
    cmd->callback([ctx, common, f] {
      ctx->action = [common, f] {
        const pb::Config c = Prepare(*common, {}, false);
        SetTorchThreads(1);
        InstallStopHandlers();
        return RunActor(c, f->actor_id);
      };
    });
  }
}

}  // namespace skysep::cli
