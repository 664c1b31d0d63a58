#include "runtime/inproc_trainer.h"

#include <cstring>
#include <filesystem>

#include <fmt/format.h>
#include <torch/torch.h>

#include "actor/actor_runner.h"
#include "common/seeds.h"
#include "common/error.h"
#include "common/inproc_transport.h"
#include "common/log.h"
#include "learner/batch_source.h"
#include "learner/learner_loop.h"
#include "learner/learner_runner.h"
#include "proto/status.pb.h"
#include "replay/replay_server.h"
#include "replay/service.h"
#include "replay/table_file.h"
#include "runtime/endpoints.h"
#include "runtime/run_plan.h"
#include "runtime/table_start.h"

namespace skysep::runtime {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
namespace {

std::string TorchRngState() {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  const auto t = gen.get_state();
  return std::string(static_cast<const char*>(t.data_ptr()), static_cast<size_t>(t.numel()));
}

void SetTorchRngState(const std::string& s) {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  auto t = torch::empty({static_cast<int64_t>(s.size())}, torch::kUInt8);
  std::memcpy(t.data_ptr(), s.data(), s.size());
  gen.set_state(t);
}

// The replay as the trainer runs it: no rate limiter (the fixed schedule is the rate).
}  // namespace

// Topics first (the loops hold their endpoints), then the actor before the learner: each seeds
// the torch generator as its process would, and the learner's networks are initialised last.
struct InprocTrainer::Parts {
  // The same endpoints per role as the processes open (runtime/endpoints.h), in memory.
  runtime::InprocBus bus;
  runtime::ActorEndpoints<runtime::InprocBus> actor_io = runtime::OpenActor(bus, 0, false);
  runtime::ReplayEndpoints<runtime::InprocBus> replay_io = runtime::OpenReplay(bus, 1);
  runtime::LearnerEndpoints<runtime::InprocBus> learner_io =
      runtime::OpenLearner(bus, 0, /*statuses=*/false);

  std::atomic<bool> stop{false};
  std::atomic<bool> one_try{true};  // the replay samples once per request: nothing to wait for

  std::unique_ptr<actor::ActorRunner> actor;
  std::unique_ptr<replay::ReplayService> service;
  std::unique_ptr<replay::ReplayServer> server;
  std::unique_ptr<learner::RequestingBatchSource> source;
  std::unique_ptr<learner::LearnerLoop> loop;
  std::unique_ptr<learner::LearnerRunner> runner;
};

InprocTrainer::InprocTrainer(const pb::Config& config, const std::string& run_dir, bool resume,
                             bool accept_older_table)
    : config_(config), run_dir_(run_dir), p_(std::make_unique<Parts>()) {
  Parts& p = *p_;
  if (config.learner().num_learners() > 1) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("learner.num_learners = {}: data-parallel learners are processes; "
                            "use --transport dds (this run is in process: transport.kind = "
                            "inproc)",
                            config.learner().num_learners()));
  }
  const RunPlan plan = PlanRun(config, run_dir);
  const std::string& ckpt = plan.paths.checkpoint;
  learner::CheckpointMeta meta;
  if (resume) meta = learner::ReadCheckpointMeta(ckpt);  // before anything is written
  if (resume && meta.env_rng.size() != static_cast<size_t>(config.actor().num_envs())) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("checkpoint '{}' has {} envs; actor.num_envs = {}", ckpt,
                            meta.env_rng.size(), config.actor().num_envs()));
  }
  p.actor = std::make_unique<actor::ActorRunner>(
      config, 0,
      actor::ActorTopics{p.actor_io.steps.get(), p.actor_io.episodes.get(),
                         p.actor_io.weights.get(), p.actor_io.permit.get(),
                         p.actor_io.control.get()},
      &p.stop);
  // Unthrottled: the fixed order of Round sets the samples per insert.
  p.service = std::make_unique<replay::ReplayService>(config.replay(), plan.limits.record,
                                                      seeds::ReplaySampling(config.run().seed()),
                                                      /*samples_per_insert=*/0);
  // The replay process's table policy (table_start.h): the table saved after the checkpoint's
  // step continues the run exactly; none refills; an older one (a crash after a later
  // checkpoint) is refused unless accepted. Decided before anything of the run is written.
  const TableStart table = StartTable(p.service.get(), plan.paths, resume, accept_older_table);
  // No snapshots: the table is saved with the run's end (Run).
  p.server = std::make_unique<replay::ReplayServer>(
      p.service.get(),
      replay::ReplayTopics{p.replay_io.steps.get(),
                           p.replay_io.requests.get(),
                           p.replay_io.batches.get(),
                           p.replay_io.status.get(),
                           p.replay_io.permit.get(),
                           {}},
      replay::ReplayServerOptions{plan.paths.table, plan.step_transitions,
                                  /*snapshot_every_s=*/0});
  p.bus.Queue(runtime::kBatchRequests).OnPublish([&p] { p.server->Serve(0ms, p.one_try); });
  p.source = std::make_unique<learner::RequestingBatchSource>(
      config, p.learner_io.requests.get(), p.learner_io.batches.get(),
      learner::RequestOptions{/*prefetch=*/1, /*resend_after=*/0ms});
  learner::LearnerOptions options;
  options.periodic_checkpoints = false;  // only between episodes (Run), so resumes are exact
  options.checkpoint_extras = [this](learner::CheckpointMeta* m) {
    m->counters.env_steps = env_steps_;
    m->env_rng = p_->actor->loop().EpisodeRngStates();
    m->sample_rng = p_->service->rng_state();
    m->torch_rng = TorchRngState();
  };
  p.loop = std::make_unique<learner::LearnerLoop>(config, run_dir, resume, p.source.get(),
                                                  p.learner_io.weights.get(), options);
  p.runner = std::make_unique<learner::LearnerRunner>(
      config, p.loop.get(),
      learner::LearnerTopics{p.learner_io.episodes.get(), p.learner_io.stop.get(),
                             p.learner_io.status.get()},
      &p.stop);
  if (resume) {
    env_steps_ = meta.counters.env_steps;
    const uint64_t per_env = static_cast<uint64_t>(meta.counters.episodes) /
                             static_cast<uint64_t>(config.actor().num_envs());
    p.actor->loop().RestartEpisodes(meta.env_rng, per_env);
    p.service->set_rng_state(meta.sample_rng);
    SetTorchRngState(meta.torch_rng);
    RecordTableStart(table, plan.paths, config.replay().min_size_transitions());
    log::Get("train")->info(
        "resuming {} at episode {} ({} updates){}", run_dir, meta.counters.episodes,
        meta.counters.updates,
        p.service->Transitions() > 0
            ? fmt::format(", {} transitions in the replay table", p.service->Transitions())
            : std::string("; the replay table refills first"));
  }
  last_checkpoint_updates_ = p.loop->updates();
}

InprocTrainer::~InprocTrainer() = default;

learner::TrainCounters InprocTrainer::counters() const {
  return {p_->loop->episodes(), env_steps_, p_->loop->updates()};
}
const std::vector<sim::EpisodeMetrics>& InprocTrainer::history() const {
  return p_->loop->history();
}
const learner::Sac& InprocTrainer::sac() const { return p_->loop->sac(); }

void InprocTrainer::Round() {
  Parts& p = *p_;
  const int update_every = config_.learner().update_every_env_steps();
  const int64_t before = env_steps_;
  SKYSEP_CHECK(p.actor->Step(0ms), "in-process trainer: the actor did not step");
  p.server->Poll(0ms);
  env_steps_ += p.actor->loop().num_envs();
  // One update per update_every env steps, once the table holds min_size transitions.
  const int64_t due = env_steps_ / update_every - before / update_every;
  for (int64_t k = 0; k < due; ++k) {
    if (p.service->Transitions() < config_.replay().min_size_transitions()) break;
    if (p.loop->Step(0ms) != learner::LearnerLoop::StepResult::kUpdated) {
      throw Error(ErrorCode::kInternal, "in-process trainer: the replay answered no batch");
    }
  }
  p.runner->TakeEpisodes(0ms);
  p.runner->Report();
}

void InprocTrainer::Checkpoint() {
  p_->loop->Checkpoint();
  last_checkpoint_updates_ = p_->loop->updates();
}

void InprocTrainer::Run(const std::atomic<bool>* stop) {
  Parts& p = *p_;
  const sim::EnvParams params = sim::ResolveEnvParams(config_.env());
  log::Get("train")->info(
      "training {} ({}, {} networks) on profile {}: {} episodes of {} aircraft, {} envs, batch "
      "{} {}, one update per {} env steps",
      nets::ArchitectureName(config_.learner().architecture()),
      config_.learner().algorithm() == pb::SAC_VALUE ? "sac_value" : "sac_twin_q",
      nets::NetworksName(config_.learner().networks()), sim::ProfileName(params.profile),
      config_.run().episodes(), params.num_aircraft, config_.actor().num_envs(),
      config_.learner().batch_size(),
      config_.learner().batch_mode() == pb::JOINT_STEPS ? "joint steps" : "agent rows",
      config_.learner().update_every_env_steps());
  const auto stopped = [&] { return stop && stop->load(); };
  p.loop->PublishWeights();
  while (!p.loop->done() && !stopped()) {
    const int64_t episodes = p.loop->episodes();
    while (p.loop->episodes() == episodes) Round();
    // Every env's episode ended: the actor acts with the learner's weights from here on.
    p.loop->PublishWeights();
    if (p.loop->updates() - last_checkpoint_updates_ >=
        config_.learner().checkpoint_every_updates()) {
      Checkpoint();
    }
  }
  Checkpoint();
  p.server->SaveTable("for a resume");
  p.runner->Report(/*final=*/true);
  if (stopped()) log::Get("train")->info("stopped on request after episode {}", p.loop->episodes());
}

}  // namespace skysep::runtime
