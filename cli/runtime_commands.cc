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
#include "learner/episode_log.h"
#include "learner/gloo_group.h"
#include "learner/learner_loop.h"
#include "learner/learner_runner.h"
#include "proto/status.pb.h"
#include "replay/replay_config.h"
#include "replay/replay_server.h"
#include "replay/service.h"
#include "replay/table_file.h"
#include "runtime/endpoints.h"
#include "runtime/supervision.h"

namespace skysep::cli {

void NameProcess(const std::string& role) {
  const std::string name = ("skysep-" + role).substr(0, 15);
  prctl(PR_SET_NAME, name.c_str(), 0, 0, 0);
}

namespace {

using namespace std::chrono_literals;

std::string RunDir(const pb::Config& c) { return c.run().out_dir() + "/" + c.run().run_id(); }

// Writes `m` as protobuf text to the run directory (the ledgers a run leaves for audits).
// Writes run_dir/NAME; an earlier session's NAME (a resumed run) first moves into
// run_dir/ledgers/, named by the time it was written, so every session's ledger is kept.
void WriteLedger(const pb::Config& c, const std::string& name, const google::protobuf::Message& m) {
  std::filesystem::create_directories(RunDir(c));
  const std::filesystem::path path = RunDir(c) + "/" + name;
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    const auto written = std::filesystem::last_write_time(path, ec);
    const auto sys = std::chrono::time_point_cast<std::chrono::seconds>(
        written - std::filesystem::file_time_type::clock::now() + std::chrono::system_clock::now());
    const std::time_t t = std::chrono::system_clock::to_time_t(sys);
    char utc[32];
    std::strftime(utc, sizeof utc, "%Y%m%dT%H%M%SZ", std::gmtime(&t));
    const std::filesystem::path dir = RunDir(c) + "/ledgers";
    std::filesystem::create_directories(dir, ec);
    const std::string stem = path.stem().string();
    std::filesystem::rename(path, dir / fmt::format("{}.{}.txtpb", stem, utc), ec);
  }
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
std::unique_ptr<dds::Participant> JoinRun(const pb::Config& c, runtime::Role role) {
  return std::make_unique<dds::Participant>(
      c.transport().domain_id(), c.transport().dds_config_file(), MaxSampleBytes(c),
      runtime::RunCredentials(c, c.run().run_id(), std::string(runtime::RoleName(role))));
}

int RunReplay(const pb::Config& c, bool resume, bool accept_older_table) {
  NameProcess("replay");
  auto logger = log::Get("replay");
  auto p = JoinRun(c, runtime::Role::kReplay);
  runtime::DdsBus bus(*p, c.run().run_id(), wire::RunLimitsFor(c));
  auto e = runtime::OpenReplay(bus, c.learner().num_learners());
  std::vector<Publisher<pb::SampledBatch>*> rank_batch_writers;
  for (const auto& w : e.rank_batches) rank_batch_writers.push_back(w.get());
  const pb::ReplayConfig& rc = c.replay();
  const double samples_per_insert = replay::EffectiveSamplesPerInsert(c);
  replay::ReplayService service(rc, wire::RunLimitsFor(c).record,
                                seeds::ReplaySampling(c.run().seed()), samples_per_insert);
  // The table is saved every replay.snapshot_every_s and when the service stops, and restored
  // by --resume. A save cut short (SIGKILL) leaves its temporary and the previous table.
  const std::string table_path = RunDir(c) + "/" + replay::kTableFile;
  const std::string ckpt = RunDir(c) + "/" + learner::kCheckpointFile;
  if (replay::PrepareTable(&service, table_path, ckpt, resume, accept_older_table) == 0 && resume &&
      std::filesystem::exists(ckpt)) {
    learner::AppendRunEvent(RunDir(c),
                            {learner::ReadCheckpointMeta(ckpt).counters.episodes, "refill",
                             fmt::format("no replay table restored: the learner waits "
                                         "for {} transitions",
                                         rc.min_size_transitions())});
  }
  logger->info("replay service up: capacity {} transitions, samples per insert {:.3g}, min size {}",
               rc.capacity_transitions(), samples_per_insert, rc.min_size_transitions());
  replay::ReplayServer server(
      c, &service,
      replay::ReplayTopics{e.steps.get(), e.requests.get(), e.batches.get(), e.status.get(),
                           e.permit.get(), rank_batch_writers},
      table_path);
  const bool saved = server.Run(e.control.get(), *stop::Flag(), [&](const pb::ReplayLedger& l) {
    WriteLedger(c, "replay_ledger.txtpb", l);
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

std::unique_ptr<LearnerGroup> JoinLearnerGroup(const pb::Config& c, const dds::Participant& p,
                                               int rank) {
  const auto& l = c.learner();
  if (l.rendezvous_port() != 0 || l.rendezvous_host() != "127.0.0.1") {
    log::Get("learner")->warn(
        "learner.rendezvous_host and learner.rendezvous_port are no longer "
        "used: the learner group meets over the run's DDS bus");
  }
  auto g = std::make_unique<LearnerGroup>();
  runtime::DdsBus bus(p, c.run().run_id(), wire::RunLimitsFor(c));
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
  auto p = JoinRun(c, runtime::Role::kLearner);
  std::unique_ptr<LearnerGroup> group;
  if (c.learner().num_learners() > 1) group = JoinLearnerGroup(c, *p, rank);
  const std::string run = c.run().run_id();
  runtime::DdsBus bus(*p, run, wire::RunLimitsFor(c));
  auto e = runtime::OpenLearner(bus, rank, /*statuses=*/true);
  learner::RequestOptions ro;
  ro.rank = rank;
  ro.batch_size = learner::BatchShare(c.learner().batch_size(), c.learner().num_learners(), rank);
  learner::RequestingBatchSource source(c, e.requests.get(), e.batches.get(), ro);
  learner::LearnerOptions lo;
  lo.collective = group ? group->group.get() : nullptr;
  learner::LearnerLoop loop(c, RunDir(c), resume, &source, e.weights.get(), lo);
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
               loop.updates(), RunDir(c));
  const bool early = outcome != learner::LearnerRunner::Outcome::kDone && !loop.done();
  return early ? runtime::kExitInterrupted : runtime::kExitOk;
}

// An actor's DDS participant and its topics: what RunActor makes again to join the run anew.
struct ActorBus {
  ActorBus(const pb::Config& c, uint32_t actor_id)
      : p(JoinRun(c, runtime::Role::kActor)),
        bus(*p, c.run().run_id(), wire::RunLimitsFor(c)),
        e(runtime::OpenActor(bus, actor_id,
                             actor_id == 0 && c.actor().trajectory_every_episodes() > 0)) {}
  std::unique_ptr<dds::Participant> p;  // declared first: destroyed last
  runtime::DdsBus bus;
  runtime::ActorEndpoints<runtime::DdsBus> e;
};

int RunActor(const pb::Config& c, uint32_t actor_id) {
  NameProcess("actor" + std::to_string(actor_id));
  auto logger = log::Get("actor");
  const std::string me = runtime::SenderName(runtime::Role::kActor, actor_id);
  auto bus = std::make_unique<ActorBus>(c, actor_id);
  const auto stopped = [] { return stop::Requested(); };
  std::function<void(const std::string&)> rejoin;
  const auto refused = [&](const std::string& why) {
    logger->warn("publish refused ({}); joining the run again with a new DDS participant", why);
    rejoin(why);
  };
  // Step records are kept until the replay's permit acknowledges them, and sent again after a
  // rejoin or a lost match; episode reports are not (several processes read them): the
  // learner counts what is lost.
  RebindingPublisher<pb::StepBatch> steps(/*keep=*/true, refused, stopped);
  RebindingPublisher<pb::EpisodeReport> episodes(/*keep=*/false, refused, stopped);
  RebindingPublisher<pb::ActorStatus> status(/*keep=*/false, refused, stopped);
  RebindingPublisher<pb::EpisodeTrajectory> trajectories(/*keep=*/false, refused, stopped);
  RebindingSubscriber<pb::Weights> weights;
  RebindingSubscriber<pb::RunControl> control;
  RebindingSubscriber<pb::InsertPermit> permit;
  const auto bind = [&] {
    steps.Bind(bus->e.steps.get());
    episodes.Bind(bus->e.episodes.get());
    status.Bind(bus->e.status.get());
    if (bus->e.trajectories) trajectories.Bind(bus->e.trajectories.get());
    weights.Bind(bus->e.weights.get());
    control.Bind(bus->e.control.get());
    permit.Bind(bus->e.permit.get());
  };
  bind();
  // Sends again the step messages after the last one the replay accepted (its permits for 2 s:
  // the newest counts what the last messages before the loss brought), under their own
  // numbers: the replay sees neither a gap nor a duplicate.
  const auto resync = [&] {
    const uint64_t last = steps.last_sequence();
    uint64_t accepted = 0;
    const auto until = std::chrono::steady_clock::now() + 2s;
    while (std::chrono::steady_clock::now() < until) {
      for (const auto& m : bus->e.permit->Take(200ms)) {
        for (const auto& s : m.message.last_step_messages()) {
          if (s.sender() == me) accepted = s.seq();
        }
      }
    }
    steps.Acknowledge(accepted);
    const uint64_t first = steps.first_kept_sequence();
    const uint64_t from = first == 0 ? last : std::max(accepted, first - 1);
    bus->e.steps->writer().set_seq(from);
    const size_t again = steps.PublishKept(from);
    logger->info("the replay had step messages through {} of {}: {} sent again", accepted, last,
                 again);
  };
  rejoin = [&](const std::string&) {
    const uint64_t last = steps.last_sequence();
    bus.reset();  // the old participant goes first: its peers see it leave
    bus = std::make_unique<ActorBus>(c, actor_id);
    bus->e.steps->writer().AdvanceSequence(
        last);  // numbered on, comparable with the replay's count
    bind();
    if (!bus->e.steps->WaitForReaders(1, 30s)) {
      logger->warn("no replay reader matched the new participant within 30 s");
    }
    logger->info("joined the run again");
    resync();
  };
  actor::ActorTopics topics{&steps,
                            &episodes,
                            &weights,
                            &permit,
                            &control,
                            &status,
                            bus->e.trajectories ? &trajectories : nullptr};
  topics.rejoin = rejoin;
  topics.resync = resync;
  topics.steps_accepted = [&](uint64_t seq) { steps.Acknowledge(seq); };
  topics.steps_unacknowledged_for = [&] { return steps.unacknowledged_for(); };
  actor::ActorRunner runner(c, actor_id, topics, stop::Flag());
  pb::ActorLedger ledger = runner.Run();
  ledger.set_actor_id(actor_id);
  WriteLedger(c, me + "_ledger.txtpb", ledger);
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
