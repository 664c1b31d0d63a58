#include "common/log.h"
#include "common/run_lock.h"
#include "common/seeds.h"
#include "common/stop.h"
#include "replay/replay_server.h"
#include "replay/service.h"
#include "runtime/endpoints.h"
#include "runtime/processes.h"
#include "runtime/supervision.h"
#include "runtime/table_start.h"

namespace skysep::runtime {

int RunReplayProcess(const pb::Config& c, bool resume, bool accept_older_table) {
  NameProcess("replay");
  auto logger = log::Get("replay");
  const RunPlan plan = PlanRun(c);
  // One replay per run, by hand or supervised: a second one would write the same table.
  const RunLock lock(plan.paths.dir, kReplayLockFile);
  auto p = JoinRun(c, plan, Role::kReplay);
  DdsBus bus(*p, c.run().run_id(), plan.limits);
  auto e = OpenReplay(bus, c.learner().num_learners());
  std::vector<Publisher<pb::SampledBatch>*> rank_batch_writers;
  for (const auto& w : e.rank_batches) rank_batch_writers.push_back(w.get());
  const pb::ReplayConfig& rc = c.replay();
  replay::ReplayService service(rc, plan.limits.record, seeds::ReplaySampling(c.run().seed()),
                                plan.samples_per_insert);
  // The table is saved every replay.snapshot_every_s and when the service stops, and restored
  // by --resume. A save cut short (SIGKILL) leaves its temporary and the previous table.
  const TableStart table = StartTable(&service, plan.paths, resume, accept_older_table);
  RecordTableStart(table, plan.paths, rc.min_size_transitions());
  logger->info("replay service up: capacity {} transitions, samples per insert {:.3g}, min size {}",
               rc.capacity_transitions(), plan.samples_per_insert, rc.min_size_transitions());
  replay::ReplayServer server(
      &service,
      replay::ReplayTopics{e.steps.get(), e.requests.get(), e.batches.get(), e.status.get(),
                           e.permit.get(), rank_batch_writers},
      replay::ReplayServerOptions{plan.paths.table, plan.step_transitions, rc.snapshot_every_s()});
  const bool saved = server.Run(e.control.get(), *stop::Flag(), [&](const pb::ReplayLedger& l) {
    WriteLedger(plan.paths, "replay_ledger.txtpb", l);
  });
  return EndWithin(saved ? kExitOk : kExitFailed, kTeardownLimit, "replay");
}

}  // namespace skysep::runtime
