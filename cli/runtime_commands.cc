// The distributed runtime's processes (replay, learner, actor): each wires its component's
// loop to DDS. The only place that does (with the monitor and the supervisor's children).
#include <sys/prctl.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <regex>
#include <thread>

#include <fmt/format.h>
#include <google/protobuf/text_format.h>

#include "actor/actor_runner.h"
#include "cli/commands.h"
#include "runtime/credentials.h"
#include "common/seeds.h"
#include "common/checkpoint_file.h"
#include "common/config.h"
#include "common/dds_transport.h"
#include "common/error.h"
#include "common/log.h"
#include "common/rebinding_transport.h"
#include "common/stop.h"
#include "common/torch_runtime.h"
#include "common/wire_checks.h"
#include "learner/batch_source.h"
#include "learner/bus_store.h"
#include "learner/checkpoint.h"
#include "learner/gloo_group.h"
#include "learner/learner_loop.h"
#include "learner/learner_runner.h"
#include "proto/status.pb.h"
#include "replay/replay_server.h"
#include "replay/service.h"
#include "replay/table_file.h"
#include "runtime/endpoints.h"
#include "runtime/run_plan.h"
#include "runtime/table_start.h"
#include "runtime/supervision.h"

namespace skysep::cli {

void NameProcess(const std::string& role) {
  const std::string name = ("skysep-" + role).substr(0, 15);
  prctl(PR_SET_NAME, name.c_str(), 0, 0, 0);
}

namespace {

using namespace std::chrono_literals;

// Writes `m` as protobuf text to the run directory (the ledgers a run leaves for audits).
// Writes run_dir/NAME; an earlier session's NAME (a resumed run) first moves into
// run_dir/ledgers/, named by the time it was written, so every session's ledger is kept.
void WriteLedger(const runtime::RunPaths& run, const std::string& name,
                 const google::protobuf::Message& m) {
  std::filesystem::create_directories(run.dir);
  const std::filesystem::path path = run.File(name);
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    const auto written = std::filesystem::last_write_time(path, ec);
    const auto sys = std::chrono::time_point_cast<std::chrono::seconds>(
        written - std::filesystem::file_time_type::clock::now() + std::chrono::system_clock::now());
    const std::time_t t = std::chrono::system_clock::to_time_t(sys);
    char utc[32];
    std::strftime(utc, sizeof utc, "%Y%m%dT%H%M%SZ", std::gmtime(&t));
    const std::filesystem::path dir = run.ledgers;
    std::filesystem::create_directories(dir, ec);
    const std::string stem = path.stem().string();
    std::filesystem::rename(path, dir / fmt::format("{}.{}.txtpb", stem, utc), ec);
  }
  std::string text;
  google::protobuf::TextFormat::PrintToString(m, &text);
  WriteFileAtomic(path.string(), text);
}

// This process's participant in the run, as `role` (its DDS Security identity).
std::unique_ptr<dds::Participant> JoinRun(const pb::Config& c, const runtime::RunPlan& plan,
                                          runtime::Role role) {
  return std::make_unique<dds::Participant>(
      c.transport().domain_id(), c.transport().dds_config_file(), plan.max_sample_bytes,
      runtime::RunCredentials(c, c.run().run_id(), std::string(runtime::RoleName(role))));
}

int RunReplay(const pb::Config& c, bool resume, bool accept_older_table) {
  NameProcess("replay");
  auto logger = log::Get("replay");
  const runtime::RunPlan plan = runtime::PlanRun(c);
  auto p = JoinRun(c, plan, runtime::Role::kReplay);
  runtime::DdsBus bus(*p, c.run().run_id(), plan.limits);
  auto e = runtime::OpenReplay(bus, c.learner().num_learners());
  std::vector<Publisher<pb::SampledBatch>*> rank_batch_writers;
  for (const auto& w : e.rank_batches) rank_batch_writers.push_back(w.get());
  const pb::ReplayConfig& rc = c.replay();
  replay::ReplayService service(rc, plan.limits.record, seeds::ReplaySampling(c.run().seed()),
                                plan.samples_per_insert);
  // The table is saved every replay.snapshot_every_s and when the service stops, and restored
  // by --resume. A save cut short (SIGKILL) leaves its temporary and the previous table.
  const runtime::TableStart table =
      runtime::StartTable(&service, plan.paths, resume, accept_older_table);
  runtime::RecordTableStart(table, plan.paths, rc.min_size_transitions());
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
  if (!saved) return runtime::kExitFailed;
  return runtime::kExitOk;
}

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
  runtime::LearnerStoreEndpoints<runtime::DdsBus> topics;  // first: destroyed last
  c10::intrusive_ptr<learner::BusStore> store;
  std::unique_ptr<learner::GlooGroup> group;
};

std::unique_ptr<LearnerGroup> JoinLearnerGroup(const pb::Config& c, const runtime::RunPlan& plan,
                                               const dds::Participant& p, int rank) {
  const auto& l = c.learner();
  if (l.rendezvous_port() != 0 || l.rendezvous_host() != "127.0.0.1") {
    log::Get("learner")->warn(
        "learner.rendezvous_host and learner.rendezvous_port are no longer "
        "used: the learner group meets over the run's DDS bus");
  }
  auto g = std::make_unique<LearnerGroup>();
  runtime::DdsBus bus(p, c.run().run_id(), plan.limits);
  g->topics = runtime::OpenLearnerStore(bus, rank);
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

int RunLearner(const pb::Config& c, bool resume, int rank) {
  NameProcess(rank == 0 ? "learner" : "learner" + std::to_string(rank));
  auto logger = log::Get("learner");
  if (rank >= c.learner().num_learners()) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("--rank = {}: must be < learner.num_learners = {}", rank,
                            c.learner().num_learners()));
  }
  const runtime::RunPlan plan = runtime::PlanRun(c);
  auto p = JoinRun(c, plan, runtime::Role::kLearner);
  std::unique_ptr<LearnerGroup> group;
  if (c.learner().num_learners() > 1) group = JoinLearnerGroup(c, plan, *p, rank);
  runtime::DdsBus bus(*p, c.run().run_id(), plan.limits);
  auto e = runtime::OpenLearner(bus, rank, /*statuses=*/true);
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
    return early ? runtime::kExitInterrupted : runtime::kExitOk;
  }
  logger->info("learner {}: {} episodes, {} updates; outputs in {}",
               loop.done() ? "done" : "stopped early (checkpoint written)", loop.episodes(),
               loop.updates(), plan.paths.dir);
  const bool early = outcome != learner::LearnerRunner::Outcome::kDone && !loop.done();
  return early ? runtime::kExitInterrupted : runtime::kExitOk;
}

// An actor's DDS participant and its topics: what an ActorSession makes again to rejoin.
struct ActorBus {
  ActorBus(const pb::Config& c, const runtime::RunPlan& plan, uint32_t actor_id)
      : p(JoinRun(c, plan, runtime::Role::kActor)),
        bus(*p, c.run().run_id(), plan.limits),
        e(runtime::OpenActor(bus, actor_id,
                             actor_id == 0 && c.actor().trajectory_every_episodes() > 0)) {}
  std::unique_ptr<dds::Participant> p;  // declared first: destroyed last
  runtime::DdsBus bus;
  runtime::ActorEndpoints<runtime::DdsBus> e;
};

// An actor process's place in the run: topics that outlive its DDS participant. A refused
// publish makes a new participant (Rejoin); step records are kept until the replay's permit
// acknowledges them and sent again after a rejoin or a lost match (Resync); episode reports
// are not (several processes read them): the learner counts what is lost. Holds itself in
// callbacks: neither copied nor moved.
class ActorSession {
 public:
  ActorSession(const pb::Config& c, const runtime::RunPlan& plan, uint32_t actor_id)
      : c_(c),
        plan_(plan),
        actor_id_(actor_id),
        me_(runtime::SenderName(runtime::Role::kActor, actor_id)),
        logger_(log::Get("actor")),
        bus_(std::make_unique<ActorBus>(c, plan, actor_id)) {
    Bind();
  }
  ActorSession(const ActorSession&) = delete;
  ActorSession& operator=(const ActorSession&) = delete;

  actor::ActorTopics Topics() {
    actor::ActorTopics t{&steps_,
                         &episodes_,
                         &weights_,
                         &permit_,
                         &control_,
                         &status_,
                         bus_->e.trajectories ? &trajectories_ : nullptr};
    t.rejoin = [this](const std::string&) { Rejoin(); };
    t.resync = [this] { Resync(); };
    t.steps_accepted = [this](uint64_t seq) { steps_.Acknowledge(seq); };
    t.steps_unacknowledged_for = [this] { return steps_.unacknowledged_for(); };
    return t;
  }
  const std::string& me() const { return me_; }

 private:
  void Refused(const std::string& why) {
    logger_->warn("publish refused ({}); joining the run again with a new DDS participant", why);
    Rejoin();
  }

  void Bind() {
    steps_.Bind(bus_->e.steps.get());
    episodes_.Bind(bus_->e.episodes.get());
    status_.Bind(bus_->e.status.get());
    if (bus_->e.trajectories) trajectories_.Bind(bus_->e.trajectories.get());
    weights_.Bind(bus_->e.weights.get());
    control_.Bind(bus_->e.control.get());
    permit_.Bind(bus_->e.permit.get());
  }

  // Sends again the step messages after the last one the replay accepted (its permits for 2 s:
  // the newest counts what the last messages before the loss brought), under their own
  // numbers: the replay sees neither a gap nor a duplicate.
  void Resync() {
    const uint64_t last = steps_.last_sequence();
    uint64_t accepted = 0;
    const auto until = std::chrono::steady_clock::now() + 2s;
    while (std::chrono::steady_clock::now() < until) {
      for (const auto& m : bus_->e.permit->Take(200ms)) {
        for (const auto& s : m.message.last_step_messages()) {
          if (s.sender() == me_) accepted = s.seq();
        }
      }
    }
    steps_.Acknowledge(accepted);
    const uint64_t first = steps_.first_kept_sequence();
    const uint64_t from = first == 0 ? last : std::max(accepted, first - 1);
    bus_->e.steps->writer().set_seq(from);
    const size_t again = steps_.PublishKept(from);
    logger_->info("the replay had step messages through {} of {}: {} sent again", accepted, last,
                  again);
  }

  void Rejoin() {
    const uint64_t last = steps_.last_sequence();
    bus_.reset();  // the old participant goes first: its peers see it leave
    bus_ = std::make_unique<ActorBus>(c_, plan_, actor_id_);
    bus_->e.steps->writer().AdvanceSequence(last);  // numbered on: comparable with the replay's
    Bind();
    if (!bus_->e.steps->WaitForReaders(1, 30s)) {
      logger_->warn("no replay reader matched the new participant within 30 s");
    }
    logger_->info("joined the run again");
    Resync();
  }

  static bool Stopped() { return stop::Requested(); }

  const pb::Config& c_;
  const runtime::RunPlan& plan_;
  const uint32_t actor_id_;
  const std::string me_;
  std::shared_ptr<spdlog::logger> logger_;
  std::unique_ptr<ActorBus> bus_;
  const std::function<void(const std::string&)> refused_ = [this](const std::string& why) {
    Refused(why);
  };
  RebindingPublisher<pb::StepBatch> steps_{/*keep=*/true, refused_, Stopped};
  RebindingPublisher<pb::EpisodeReport> episodes_{/*keep=*/false, refused_, Stopped};
  RebindingPublisher<pb::ActorStatus> status_{/*keep=*/false, refused_, Stopped};
  RebindingPublisher<pb::EpisodeTrajectory> trajectories_{/*keep=*/false, refused_, Stopped};
  RebindingSubscriber<pb::Weights> weights_;
  RebindingSubscriber<pb::RunControl> control_;
  RebindingSubscriber<pb::InsertPermit> permit_;
};

int RunActor(const pb::Config& c, uint32_t actor_id) {
  NameProcess("actor" + std::to_string(actor_id));
  const runtime::RunPlan plan = runtime::PlanRun(c);
  ActorSession session(c, plan, actor_id);
  actor::ActorRunner runner(c, actor_id, session.Topics(), stop::Flag());
  pb::ActorLedger ledger = runner.Run();
  ledger.set_actor_id(actor_id);
  WriteLedger(plan.paths, session.me() + "_ledger.txtpb", ledger);
  return 0;
}

struct ProcessFlags {
  uint32_t actor_id = 0;
  int rank = 0;
  bool resume = false;
  bool accept_older_table = false;
};

}  // namespace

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
        stop::InstallHandlers();
        return RunReplay(c, f->resume, f->accept_older_table);
      };
    });
  }
  {
    CLI::App* cmd = app->add_subcommand("learner", "Run the SAC learner process");
    auto common = AddCommonOptions(cmd);
    auto f = std::make_shared<ProcessFlags>();
    cmd->add_flag("--resume", f->resume, "Continue from the run's checkpoint");
    cmd->add_option("--rank", f->rank,
                    "This process's rank among learner.num_learners data-parallel learners "
                    "(rank 0 reads and writes the run directory)")
        ->check(CLI::Range(0, 63));
    cmd->callback([ctx, common, f] {
      ctx->action = [common, f] {
        const pb::Config c = Prepare(*common, {}, true);
        stop::InstallHandlers();
        return RunLearner(c, f->resume, f->rank);
      };
    });
  }
  {
    CLI::App* cmd =
        app->add_subcommand("actor", "Run an actor process: step scenarios, publish transitions");
    auto common = AddCommonOptions(cmd);
    auto f = std::make_shared<ProcessFlags>();
    cmd->add_option("--actor-id", f->actor_id, "This actor's id, unique in the run")
        ->check(CLI::Range(0, 100000));
    cmd->callback([ctx, common, f] {
      ctx->action = [common, f] {
        const pb::Config c = Prepare(*common, {}, false);
        SetTorchThreads(1);
        stop::InstallHandlers();
        return RunActor(c, f->actor_id);
      };
    });
  }
}

}  // namespace skysep::cli
