#include <chrono>
#include <memory>
#include <regex>

#include <fmt/format.h>

#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/stop.h"
#include "learner/batch_source.h"
#include "learner/bus_store.h"
#include "learner/gloo_group.h"
#include "learner/learner_loop.h"
#include "learner/learner_runner.h"
#include "runtime/endpoints.h"
#include "runtime/processes.h"
#include "runtime/supervision.h"

namespace skysep::runtime {
namespace {

// Where the learner group's Gloo connections go: loopback, or the interface (name or address)
// that the user's DDS file names for this machine.
void BindGlooLikeDds(const pb::Config& c, learner::GlooOptions* o) {
  const std::string& file = c.transport().dds_config_file();
  if (file.empty()) {
    o->bind_interface = "lo";
    return;
  }
  const std::string xml = ReadFile(file);
  std::smatch m;
  if (std::regex_search(xml, m,
                        std::regex(R"re(<NetworkInterface\b[^>]*\baddress\s*=\s*"([^"]+)")re")) ||
      std::regex_search(xml, m, std::regex(R"re(<NetworkInterfaceAddress>\s*([^<\s]+)\s*<)re"))) {
    o->bind_address = m[1];
  } else if (std::regex_search(
                 xml, m, std::regex(R"re(<NetworkInterface\b[^>]*\bname\s*=\s*"([^"]+)")re"))) {
    o->bind_interface = m[1];
  } else {
    throw Error(
        ErrorCode::kInvalidArgument,
        fmt::format("transport.dds_config_file '{}' names no <NetworkInterface address=...> "
                    "or name=...: data-parallel learners bind their Gloo connections to "
                    "the interface DDS uses, so the file must name one",
                    file));
  }
}

// A learner rank's place in the data-parallel group: the group's store over the run's bus
// (rank 0 answers on skysep/learner_store, the others ask) and the Gloo group it forms.
// Members are destroyed in reverse: the group, then the store, then its topics.
struct LearnerGroup {
  LearnerStoreEndpoints<DdsBus> topics;  // first: destroyed last
  c10::intrusive_ptr<learner::BusStore> store;
  std::unique_ptr<learner::GlooGroup> group;
};

std::unique_ptr<LearnerGroup> JoinLearnerGroup(const pb::Config& c, const RunPlan& plan,
                                               const dds::Participant& p, int rank) {
  const auto& l = c.learner();
  if (l.rendezvous_port() != 0 || l.rendezvous_host() != "127.0.0.1") {
    log::Get("learner")->warn(
        "learner.rendezvous_host and learner.rendezvous_port are no longer "
        "used: the learner group meets over the run's DDS bus");
  }
  auto g = std::make_unique<LearnerGroup>();
  DdsBus bus(p, c.run().run_id(), plan.limits);
  g->topics = OpenLearnerStore(bus, rank);
  learner::BusStoreTopics t;
  t.requests_in = g->topics.requests_in.get();
  t.replies_out = g->topics.replies_out.get();
  t.requests_out = g->topics.requests_out.get();
  t.replies_in = g->topics.replies_in.get();
  const auto timeout =
      std::chrono::milliseconds(static_cast<int64_t>(l.collective_timeout_s() * 1000));
  g->store = c10::make_intrusive<learner::BusStore>(rank, l.num_learners(), t, timeout);
  learner::GlooOptions o;
  o.rank = rank;
  o.size = l.num_learners();
  o.timeout = timeout;
  BindGlooLikeDds(c, &o);
  g->group = std::make_unique<learner::GlooGroup>(o, c10::intrusive_ptr<c10d::Store>(g->store));
  return g;
}

}  // namespace

int RunLearnerProcess(const pb::Config& c, bool resume, int rank) {
  NameProcess(rank == 0 ? "learner" : "learner" + std::to_string(rank));
  auto logger = log::Get("learner");
  if (rank >= c.learner().num_learners()) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("--rank = {}: must be < learner.num_learners = {}", rank,
                            c.learner().num_learners()));
  }
  const RunPlan plan = PlanRun(c);
  auto p = JoinRun(c, plan, Role::kLearner);
  std::unique_ptr<LearnerGroup> group;
  if (c.learner().num_learners() > 1) group = JoinLearnerGroup(c, plan, *p, rank);
  DdsBus bus(*p, c.run().run_id(), plan.limits);
  auto e = OpenLearner(bus, rank, /*statuses=*/true);
  learner::RequestOptions ro;
  ro.rank = rank;
  ro.batch_size = learner::BatchShare(c.learner().batch_size(), c.learner().num_learners(), rank);
  learner::RequestingBatchSource source(c, e.requests.get(), e.batches.get(), ro);
  learner::LearnerOptions lo;
  lo.collective = group ? group->group.get() : nullptr;
  learner::LearnerLoop loop(c, plan.paths.dir, resume, &source, e.weights.get(), lo);
  // Rank 0's: the episode reports, the replay's and the actors' statuses (the verdict on its
  // progress line), and the run's stop when it ends.
  learner::LearnerTopics lt{e.episodes.get(), e.stop.get(), e.status.get()};
  lt.replay_status = e.replay_status.get();
  lt.actor_status = e.actor_status.get();
  if (rank == 0) lt.stop_out = e.control.get();
  learner::LearnerRunner runner(c, &loop, lt, stop::Flag());
  const auto outcome = runner.Run();
  if (rank != 0) {
    logger->info("learner rank {}: {} updates", rank, loop.updates());
    const bool early = outcome != learner::LearnerRunner::Outcome::kDone;
    return EndWithin(early ? kExitInterrupted : kExitOk, kTeardownLimit, "learner");
  }
  logger->info("learner {}: {} episodes, {} updates; outputs in {}",
               loop.done() ? "done" : "stopped early (checkpoint written)", loop.episodes(),
               loop.updates(), plan.paths.dir);
  const bool early = outcome != learner::LearnerRunner::Outcome::kDone && !loop.done();
  return EndWithin(early ? kExitInterrupted : kExitOk, kTeardownLimit, "learner");
}

}  // namespace skysep::runtime
