// The replay process's work over the transport seam: step batches in (each sender's records
// counted in a ledger), the actors' insert permit out, batch requests answered, status each
// second, and snapshots of the table. The `skysep replay` program calls Run (Poll on its thread,
// Serve on a second one, then the stop sequence); the single-process trainer calls Poll and
// Serve in turn.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/transport.h"
#include "proto/config.pb.h"
#include "proto/status.pb.h"
#include "proto/wire.pb.h"
#include "replay/service.h"

namespace skysep::replay {

struct ReplayTopics {
  Subscriber<pb::StepBatch>* steps = nullptr;
  Subscriber<pb::BatchRequest>* requests = nullptr;
  Publisher<pb::SampledBatch>* batches = nullptr;
  Publisher<pb::ReplayStatus>* status = nullptr;
  Publisher<pb::InsertPermit>* permit = nullptr;
  // Data-parallel learners: rank R's batches (R >= 1; R = 0 is `batches`), by request stream.
  std::vector<Publisher<pb::SampledBatch>*> rank_batches;
};

// Removes the remains of a save cut short (`table_path`.tmp) and, with `resume`, restores the
// table into `service`. A table older than `checkpoint_path` (the replay's last save came before
// the learner's last checkpoint) is refused unless `accept_older`: it lacks transitions the
// learner had trained on. Returns the transitions restored (0 without a table).
int64_t PrepareTable(ReplayService* service, const std::string& table_path,
                     const std::string& checkpoint_path, bool resume, bool accept_older);

struct ReplayServerOptions {
  std::string table_path;        // where snapshots and SaveTable write
  int64_t step_transitions = 1;  // one step message of an actor (every env): the permit's unit
  double snapshot_every_s = 0;   // > 0: a snapshot when this long has passed since the last;
                                 // 0: none (the in-process trainer saves at the run's end)
};

class ReplayServer {
 public:
  ReplayServer(ReplayService* service, ReplayTopics topics, ReplayServerOptions options);

  // Takes the step batches that arrive within `timeout` and stores them, then updates the
  // permit (on a change, and every second), publishes the status every second and takes a
  // snapshot when one is due.
  void Poll(std::chrono::milliseconds timeout);
  // Answers the requests that arrive within `timeout`; a request waits for data (min size, the
  // rate limiter) until `stop` is set (with `stop` already set: one try of up to 500 ms).
  // Returns the batches sent. Thread: one, not Poll's.
  int Serve(std::chrono::milliseconds timeout, const std::atomic<bool>& stop);
  // After the stop: takes the records still on their way until the topic is quiet for 1 s
  // (at most 10 s: an actor that missed the stop would keep it busy).
  void Drain();
  // Saves the table; false (logged, the previous table left as it was) when it could not.
  bool SaveTable(const char* why);
  // Records stored and rejected per sender, with the transport's counts.
  pb::ReplayLedger Ledger() const;

  // The replay process's run: Serve on a second thread and Poll on this one until `control`
  // says stop (its check admits the learner's messages only) or `stop` is set; then the
  // service is cancelled, the records on their way are drained (Drain), `write_ledger` gets
  // the ledger and the table is saved. False when the save failed (logged).
  bool Run(Subscriber<pb::RunControl>* control, const std::atomic<bool>& stop,
           const std::function<void(const pb::ReplayLedger&)>& write_ledger);

 private:
  void Insert(const Received<pb::StepBatch>& b);
  void SendPermit();

  ReplayService* service_;
  ReplayTopics topics_;
  std::string table_path_;
  int64_t step_transitions_;
  std::chrono::duration<double> snapshot_every_;
  bool accepting_ = true;
  std::map<std::string, pb::SenderLedger> ledger_;
  std::chrono::steady_clock::time_point last_status_, last_permit_, last_snapshot_;
};

}  // namespace skysep::replay
