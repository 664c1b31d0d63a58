// train and eval: the subcommands that run networks.
#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <iostream>

#include "actor/evaluate.h"
#include "actor/torch_policy.h"
#include "cli/commands.h"
#include "common/error.h"
#include "common/log.h"
#include "common/nets/featurize.h"
#include "common/sim/normalization.h"
#include "common/sim/reference_policies.h"
#include "learner/checkpoint.h"
#include "learner/trainer.h"

namespace skysep::cli {
namespace {

std::string JsonNumberOrNull(const sim::RollingBest& b) {
  return b.valid ? fmt::format("{:.10g}", b.value) : "null";
}

std::string FormatBest(const sim::RollingBest& b) {
  return b.valid ? fmt::format("{:10.4f} ({:>5})", b.value, b.episode)
                 : fmt::format("{:>18}", "n/a");
}

// "checkpoint:DIR" (or a checkpoint file) -> the checkpoint file.
std::string CheckpointPath(const std::string& policy) {
  std::string p = policy.substr(std::string("checkpoint:").size());
  if (std::filesystem::is_directory(p)) p += std::string("/") + learner::kCheckpointFile;
  return p;
}

// A trained actor and what it needs to see.
struct CheckpointPolicy {
  std::unique_ptr<sim::Normalizer> normalizer;
  std::unique_ptr<nets::Featurizer> featurizer;
  std::unique_ptr<actor::TorchPolicy> policy;
};

CheckpointPolicy LoadPolicy(const std::string& path, const pb::Config& config,
                            const learner::CheckpointMeta& meta, const sim::EnvParams& params,
                            bool deterministic) {
  CheckpointPolicy c;
  c.normalizer = std::make_unique<sim::Normalizer>(meta.normstats, params, path);
  c.featurizer = std::make_unique<nets::Featurizer>(meta.config.learner().architecture(), params,
                                                    *c.normalizer);
  nets::Actor actor(c.featurizer->Spec(meta.config.learner().hidden()));
  learner::LoadCheckpointActor(path, &actor);
  (void)config;
  c.policy = std::make_unique<actor::TorchPolicy>(actor, c.featurizer.get(), deterministic);
  return c;
}

std::atomic<bool> g_stop{false};
extern "C" void OnSigint(int) {
  if (g_stop.exchange(true)) std::_Exit(130);  // a second Ctrl-C stops at once
}

}  // namespace

void AddEvalCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand("eval", "Evaluate a policy over episodes");
  auto common = AddCommonOptions(cmd);
  struct Flags : SimFlags {
    std::string policy = "no-drift";
    int episodes = 100;
    bool json = false;
    bool deterministic = false;
  };
  auto f = std::make_shared<Flags>();
  cmd->add_option("--policy", f->policy, "no-drift, random or checkpoint:DIR")
      ->capture_default_str();
  cmd->add_option("--episodes", f->episodes, "Episodes to run")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  AddSimFlags(cmd, f.get());
  cmd->add_flag("--deterministic", f->deterministic,
                "Trained policies: act with the mean action instead of sampling");
  cmd->add_flag("--json", f->json, "Print one JSON object instead of a table");
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      const bool trained = f->policy.rfind("checkpoint:", 0) == 0;
      learner::CheckpointMeta meta;
      std::string path;
      if (trained) {
        path = CheckpointPath(f->policy);
        meta = learner::ReadCheckpointMeta(path);
      }
      // A checkpoint's own config is the base: the env it was trained on, unless overridden.
      const pb::Config config =
          Prepare(*common, f->Overrides(), /*uses_torch=*/trained, trained ? &meta.config : nullptr);
      const sim::EnvParams params = sim::ResolveEnvParams(config.env());
      const uint64_t seed = config.run().seed();
      CheckpointPolicy loaded;
      std::unique_ptr<sim::Policy> reference;
      sim::Policy* policy = nullptr;
      if (trained) {
        torch::manual_seed(PolicySeed(seed));
        loaded = LoadPolicy(path, config, meta, params, f->deterministic);
        policy = loaded.policy.get();
      } else {
        reference = sim::MakeReferencePolicy(f->policy, PolicySeed(seed));
        policy = reference.get();
      }
      auto logger = log::Get("eval");
      const auto started = std::chrono::steady_clock::now();
      const actor::EvalResult r = actor::Evaluate(
          params, policy, f->episodes, sim::EnvSeed(seed, 0, 0),
          [&](int done, int total, double rate) {
            const double elapsed =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
            logger->info("episode {}/{} ({:.0f}%), {:.0f} agent-steps/s, ETA {:.0f} s", done,
                         total, 100.0 * done / total, rate, elapsed / done * (total - done));
          });
      std::vector<double> reward, intrusions, drift;
      for (const auto& e : r.episodes) {
        reward.push_back(e.reward);
        intrusions.push_back(e.intrusions);
        drift.push_back(e.drift_deg);
      }
      const auto sr = sim::Summarize(reward, 100, /*maximize=*/true);
      const auto si = sim::Summarize(intrusions, 100, false);
      const auto sd = sim::Summarize(drift, 100, false);
      const std::string name =
          trained ? f->policy + (f->deterministic ? " (deterministic)" : " (stochastic)") : f->policy;
      if (f->json) {
        std::cout << fmt::format(
            "{{\"policy\": \"{}\", \"profile\": \"{}\", \"aircraft\": {}, \"seed\": {}, "
            "\"episodes\": {}, \"reward\": {:.10g}, \"reward_sem\": {:.10g}, "
            "\"intrusions\": {:.10g}, \"intrusions_sem\": {:.10g}, \"drift_deg\": {:.10g}, "
            "\"drift_deg_sem\": {:.10g}, \"reward_best100\": {}, \"intrusions_best100\": {}, "
            "\"drift_deg_best100\": {}, \"agent_steps_per_s\": {:.1f}}}\n",
            name, sim::ProfileName(params.profile), params.num_aircraft, seed, r.episodes.size(),
            sr.mean, sr.sem, si.mean, si.sem, sd.mean, sd.sem, JsonNumberOrNull(sr.best),
            JsonNumberOrNull(si.best), JsonNumberOrNull(sd.best), r.agent_steps_per_s);
      } else {
        std::cout << fmt::format(
            "policy {}, profile {}, {} aircraft, {} episodes, seed {}\n"
            "{:<12}{:>10} {:>9}  {:>18}\n"
            "{:<12}{:10.4f} {:9.4f}  {}\n{:<12}{:10.4f} {:9.4f}  {}\n{:<12}{:10.4f} {:9.4f}  {}\n"
            "{:.0f} agent-steps/s\n",
            name, sim::ProfileName(params.profile), params.num_aircraft, r.episodes.size(), seed,
            "", "mean", "s.e.", "best100 (episode)", "reward", sr.mean, sr.sem,
            FormatBest(sr.best), "intrusions", si.mean, si.sem, FormatBest(si.best), "drift_deg",
            sd.mean, sd.sem, FormatBest(sd.best), r.agent_steps_per_s);
        if (!sr.best.valid) std::cout << "(best100 needs at least 100 episodes)\n";
      }
      return 0;
    };
  });
}

void AddTrainCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd =
      app->add_subcommand("train", "Train a policy: all components in one process or over DDS");
  auto common = AddCommonOptions(cmd);
  struct Flags : SimFlags {
    std::string transport;
    int64_t episodes = 0;
    std::string run_id;
    std::string architecture;
    bool resume = false;
    int actors = 1;
  };
  auto f = std::make_shared<Flags>();
  cmd->add_option("--actors", f->actors, "Actor processes (DDS transport)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  cmd->add_option("--transport", f->transport, "inproc or dds (= --set transport.kind=...)")
      ->check(CLI::IsMember({"inproc", "dds"}, CLI::ignore_case));
  cmd->add_option("--episodes", f->episodes, "Episodes to train (= --set run.episodes=N)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--run-id", f->run_id, "Run name (= --set run.run_id=ID)");
  cmd->add_option("--architecture", f->architecture,
                  "abs-fnn, rel-fnn, abs-transformer or rel-transformer")
      ->check(CLI::IsMember({"abs-fnn", "rel-fnn", "abs-transformer", "rel-transformer"},
                            CLI::ignore_case));
  cmd->add_flag("--resume", f->resume, "Continue the run from its checkpoint");
  AddSimFlags(cmd, f.get());
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      std::vector<std::string> extra = f->Overrides();
      if (!f->transport.empty()) extra.push_back("transport.kind=" + f->transport);
      if (f->episodes > 0) extra.push_back("run.episodes=" + std::to_string(f->episodes));
      if (!f->run_id.empty()) extra.push_back("run.run_id=" + f->run_id);
      if (!f->architecture.empty()) extra.push_back("learner.architecture=" + f->architecture);
      const pb::Config config = Prepare(*common, extra, /*uses_torch=*/true);
      const std::string run_dir = config.run().out_dir() + "/" + config.run().run_id();
      if (!f->resume && std::filesystem::exists(run_dir + "/" + learner::kCheckpointFile)) {
        throw Error(ErrorCode::kInvalidArgument,
                    "run '" + run_dir + "' already has a checkpoint: pass --resume to continue "
                    "it, or choose another --run-id");
      }
      if (config.transport().kind() == pb::DDS) return TrainOverDds(config, *common, f->actors, f->resume);
      learner::InprocTrainer trainer(config, run_dir, f->resume);
      std::signal(SIGINT, OnSigint);
      std::signal(SIGTERM, OnSigint);
      trainer.Run(&g_stop);
      log::Get("train")->info("outputs in {}: episodes.csv, config.txtpb, {}", run_dir,
                              learner::kCheckpointFile);
      return g_stop.load() ? 130 : 0;
    };
  });
}

}  // namespace skysep::cli
