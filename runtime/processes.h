// The run's processes over DDS, one per role (`skysep replay`, `learner`, `actor`): each joins
// the run as its role (its DDS Security identity), opens its role's endpoints
// (runtime/endpoints.h) and runs its component until the run stops. The only code that wires
// the components to DDS, with the monitor's command.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "proto/config.pb.h"
#include "runtime/graph.h"
#include "runtime/run_plan.h"

namespace google::protobuf {
class Message;
}  // namespace google::protobuf

namespace skysep::dds {
class Participant;
}  // namespace skysep::dds

namespace skysep::runtime {

// `c` is a validated config; each returns an exit code of runtime/supervision.h and throws
// skysep::Error for what it cannot start with.
// The replay service; `resume` restores the run's saved table (refused if older than the
// learner's checkpoint unless `accept_older_table`).
int RunReplayProcess(const pb::Config& c, bool resume, bool accept_older_table);
// Learner rank `rank` of learner.num_learners (rank 0 reads and writes the run directory);
// `resume` continues from the run's checkpoint.
int RunLearnerProcess(const pb::Config& c, bool resume, int rank);
// Actor `actor_id`; writes its ledger to the run directory when the run stops.
int RunActorProcess(const pb::Config& c, uint32_t actor_id);

// The process's name as ps, top, ss -p and pgrep show it: "skysep-<role>" (15 characters at
// most), not "exe" from the supervisor's /proc/self/exe.
void NameProcess(const std::string& role);

// Returns `code`, and sees that the process ends with it: a teardown (the endpoints and the
// participant, destroyed after the caller returns, and the exit handlers) still going after
// `limit` logs so and ends the process with `code` at once. Called once the outputs are
// written: Cyclone DDS 0.10.2 can hang deleting a writer after failed security handshakes
// (docs/security.md), which would otherwise hold the process, and its supervisor, forever.
int EndWithin(int code, std::chrono::seconds limit, const std::string& role);
inline constexpr std::chrono::seconds kTeardownLimit{20};

// This process's participant in the run, as `role` (its DDS Security identity).
std::unique_ptr<dds::Participant> JoinRun(const pb::Config& c, const RunPlan& plan, Role role);

// Writes `m` as protobuf text to the run directory (the ledgers a run leaves for audits):
// run_dir/NAME; an earlier session's NAME (a resumed run) first moves into run_dir/ledgers/,
// named by the time it was written, so every session's ledger is kept.
void WriteLedger(const RunPaths& run, const std::string& name, const google::protobuf::Message& m);

}  // namespace skysep::runtime
