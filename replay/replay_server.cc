#include "replay/replay_server.h"

#include <filesystem>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "common/error.h"
#include "common/heap.h"
#include "common/log.h"

namespace skysep::replay {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

int64_t PrepareTable(ReplayService* service, const std::string& table_path,
                     const std::string& checkpoint_path, bool resume, bool accept_older) {
  auto logger = log::Get("replay");
  if (fs::exists(table_path + ".tmp")) {
    logger->warn("removed {}.tmp, the remains of a save that was cut short; {}", table_path,
                 fs::exists(table_path) ? "the table saved before it is intact"
                                        : "there is no earlier table");
    fs::remove(table_path + ".tmp");
  }
  if (!resume) return 0;
  if (!fs::exists(table_path)) {
    logger->warn("no replay table {}; the learner waits until the table refills", table_path);
    return 0;
  }
  if (fs::exists(checkpoint_path) &&
      fs::last_write_time(table_path) < fs::last_write_time(checkpoint_path)) {
    // A clean stop saves the table after the learner's last checkpoint; an older table lacks
    // the transitions the learner had trained on by then.
    if (!accept_older) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("--resume: the replay table {} was saved before the checkpoint {} "
                              "(the replay's last save, a snapshot or the one at its stop, came "
                              "before the learner's last checkpoint: the replay was killed or its "
                              "save failed), so it lacks the latest transitions; pass "
                              "--accept-older-table to go on with it, or delete it to refill the "
                              "table from scratch",
                              table_path, checkpoint_path));
    }
    logger->warn(
        "restoring a replay table older than the checkpoint (--accept-older-table): it "
        "lacks the transitions between its save and the checkpoint");
  }
  const auto t0 = Clock::now();
  const int64_t restored = service->Restore(table_path);
  logger->info("replay table restored: {} transitions from {} in {:.1f} s", restored, table_path,
               std::chrono::duration<double>(Clock::now() - t0).count());
  return restored;
}

ReplayServer::ReplayServer(ReplayService* service, ReplayTopics topics, ReplayServerOptions options)
    : service_(service),
      topics_(topics),
      table_path_(std::move(options.table_path)),
      step_transitions_(options.step_transitions),
      snapshot_every_(options.snapshot_every_s),
      last_status_(Clock::now()),
      last_permit_(Clock::now()),
      last_snapshot_(Clock::now()) {
  SendPermit();
}

void ReplayServer::SendPermit() {
  pb::InsertPermit m;
  m.set_accepting(accepting_);
  m.set_inserted_transitions(service_->Transitions());
  for (const auto& [sender, s] : topics_.steps->senders()) {
    pb::SenderSequence* q = m.add_last_step_messages();
    q->set_sender(sender);
    q->set_seq(s.last_seq);
  }
  topics_.permit->Publish(m);
  last_permit_ = Clock::now();
}

void ReplayServer::Insert(const Received<pb::StepBatch>& b) {
  const int stored = service_->InsertNow(b.message);
  pb::SenderLedger& l = ledger_[b.sender];
  l.set_records(l.records() + stored);
  l.set_rejected_records(l.rejected_records() + b.message.records_size() - stored);
}

void ReplayServer::Poll(std::chrono::milliseconds timeout) {
  if (snapshot_every_.count() > 0 && Clock::now() - last_snapshot_ >= snapshot_every_) {
    SaveTable("snapshot");
    last_snapshot_ = Clock::now();
  }
  for (const auto& b : topics_.steps->Take(timeout)) Insert(b);
  const bool now = service_->Accepting(step_transitions_);
  if (now != accepting_ || Clock::now() - last_permit_ >= 1s) {
    accepting_ = now;
    SendPermit();
  }
  if (Clock::now() - last_status_ >= 1s) {
    last_status_ = Clock::now();
    pb::ReplayStatus s = service_->Status();
    s.set_dropped_records(s.dropped_records() + topics_.steps->stats().dropped());
    topics_.status->Publish(s);
    log::Get("replay")->debug("{} transitions, {:.0f} inserts/s, {:.0f} samples/s", s.transitions(),
                              s.inserts_per_s(), s.samples_per_s());
  }
}

int ReplayServer::Serve(std::chrono::milliseconds timeout, const std::atomic<bool>& stop) {
  auto logger = log::Get("replay");
  int sent = 0;
  for (const auto& req : topics_.requests->Take(timeout)) {
    logger->debug("batch request {} arrived", req.message.request_id());
    std::optional<pb::SampledBatch> b;
    do {
      b = service_->Sample(static_cast<pb::BatchMode>(req.message.batch_mode()),
                           req.message.batch_size(), 500ms, req.message.stream());
      if (!b) logger->debug("batch request {} waits for data", req.message.request_id());
    } while (!b && !stop.load());
    if (!b) break;
    b->set_request_id(req.message.request_id());
    const uint32_t stream = req.message.stream();
    Publisher<pb::SampledBatch>* out = stream == 0 || stream > topics_.rank_batches.size()
                                           ? topics_.batches
                                           : topics_.rank_batches[stream - 1];
    out->WaitForReaders(1, 2s);  // discovery of the requester may lag
    out->Publish(*b);
    ++sent;
    logger->debug("served batch request {} ({} transitions)", req.message.request_id(),
                  b->states_size());
  }
  return sent;
}

void ReplayServer::Drain() {
  const auto drain_end = Clock::now() + 10s;
  for (auto quiet_since = Clock::now(); Clock::now() - quiet_since < 1s;) {
    if (Clock::now() > drain_end) {
      log::Get("replay")->warn(
          "step records still arriving 10 s after the stop; saving without "
          "the rest");
      break;
    }
    const auto got = topics_.steps->Take(100ms);
    for (const auto& b : got) Insert(b);
    if (!got.empty()) quiet_since = Clock::now();
  }
}

bool ReplayServer::SaveTable(const char* why) {
  auto logger = log::Get("replay");
  try {
    const auto t0 = Clock::now();
    service_->Save(table_path_);
    heap::ReturnFreedPages();  // the snapshot's transients (common/heap.h)
    logger->info("replay table saved ({}): {} ({:.0f} MB, {:.1f} s)", why, table_path_,
                 static_cast<double>(fs::file_size(table_path_)) / 1e6,
                 std::chrono::duration<double>(Clock::now() - t0).count());
    return true;
  } catch (const Error& e) {
    logger->error("replay table not saved ({}): {}; a resume would restore an older table or none",
                  why, e.what());
    return false;
  }
}

bool ReplayServer::Run(Subscriber<pb::RunControl>* control, const std::atomic<bool>& stop,
                       const std::function<void(const pb::ReplayLedger&)>& write_ledger) {
  std::atomic<bool> stopping{false};
  std::thread serve([&] {
    while (!stopping.load()) Serve(100ms, stopping);
  });
  while (!stopping.load()) {
    for (const auto& m : control->Take(0ms)) {
      if (m.message.stop()) stopping = true;
    }
    if (stop.load()) stopping = true;
    Poll(20ms);
  }
  service_->Cancel();
  serve.join();
  Drain();
  write_ledger(Ledger());
  if (!SaveTable("for a resume")) return false;
  const pb::ReplayStatus s = service_->Status();
  log::Get("replay")->info(
      "replay service stopped: {} transitions held, {} bad records dropped, {} gaps",
      s.transitions(), s.dropped_records() + topics_.steps->stats().dropped(),
      topics_.steps->stats().gaps);
  return true;
}

pb::ReplayLedger ReplayServer::Ledger() const {
  std::map<std::string, pb::SenderLedger> ledger = ledger_;
  for (const auto& [sender, st] : topics_.steps->senders()) {
    pb::SenderLedger& l = ledger[sender];
    l.set_messages(st.messages);
    l.set_gaps(st.gaps);
    l.set_duplicates(st.duplicates);
  }
  pb::ReplayLedger out;
  for (auto& [sender, l] : ledger) {
    l.set_sender(sender);
    *out.add_senders() = l;
  }
  out.set_transitions_inserted(service_->InsertedTransitions());
  out.set_dropped_messages(topics_.steps->stats().dropped());
  return out;
}

}  // namespace skysep::replay
