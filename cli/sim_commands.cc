// eval, render and normstats: the simulator's subcommands.
#include <chrono>
#include <cstdio>
#include <iostream>

#include "actor/evaluate.h"
#include "cli/commands.h"
#include "common/error.h"
#include "common/log.h"
#include "common/sim/env.h"
#include "common/sim/normalization.h"
#include "common/sim/reference_policies.h"
#include "common/sim/render.h"
#include "common/sim/rng.h"

namespace skysep::cli {
namespace {

// Shortcut flags shared by the simulator commands; each becomes an env/run override.
struct SimFlags {
  std::string profile;
  int aircraft = 0;
  int64_t seed = -1;
  std::vector<std::string> Overrides() const {
    std::vector<std::string> o;
    if (!profile.empty()) o.push_back("env.profile=" + profile);
    if (aircraft != 0) o.push_back("env.num_aircraft=" + std::to_string(aircraft));
    if (seed >= 0) o.push_back("run.seed=" + std::to_string(seed));
    return o;
  }
};

void AddSimFlags(CLI::App* cmd, SimFlags* f) {
  cmd->add_option("--profile", f->profile, "paper or atcenv (= --set env.profile=...)")
      ->check(CLI::IsMember({"paper", "atcenv"}, CLI::ignore_case));
  cmd->add_option("--aircraft", f->aircraft, "Aircraft per scenario (= --set env.num_aircraft=N)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", f->seed, "Master seed (= --set run.seed=S)")
      ->check(CLI::NonNegativeNumber);
}

// A separate stream for a policy's draws, so that scenarios do not depend on the policy.
uint64_t PolicySeed(uint64_t seed) { return seed ^ 0x5eed5eed5eed5eedULL; }

std::string JsonNumberOrNull(const sim::RollingBest& b) {
  return b.valid ? fmt::format("{:.10g}", b.value) : "null";
}

std::string FormatBest(const sim::RollingBest& b) {
  return b.valid ? fmt::format("{:10.4f} ({:>5})", b.value, b.episode) : fmt::format("{:>18}", "n/a");
}

}  // namespace

void AddEvalCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand("eval", "Evaluate a policy over episodes");
  auto common = AddCommonOptions(cmd);
  struct Flags : SimFlags {
    std::string policy = "no-drift";
    int episodes = 100;
    bool json = false;
  };
  auto f = std::make_shared<Flags>();
  cmd->add_option("--policy", f->policy, "no-drift or random")->capture_default_str();
  cmd->add_option("--episodes", f->episodes, "Episodes to run")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  AddSimFlags(cmd, f.get());
  cmd->add_flag("--json", f->json, "Print one JSON object instead of a table");
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      const pb::Config config = Prepare(*common, f->Overrides(), /*uses_torch=*/false);
      const sim::EnvParams params = sim::ResolveEnvParams(config.env());
      const uint64_t seed = config.run().seed();
      auto policy = sim::MakeReferencePolicy(f->policy, PolicySeed(seed));
      auto logger = log::Get("eval");
      const auto started = std::chrono::steady_clock::now();
      const actor::EvalResult r = actor::Evaluate(
          params, policy.get(), f->episodes, sim::EnvSeed(seed, 0, 0),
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
      if (f->json) {
        std::cout << fmt::format(
            "{{\"policy\": \"{}\", \"profile\": \"{}\", \"aircraft\": {}, \"seed\": {}, "
            "\"episodes\": {}, \"reward\": {:.10g}, \"reward_sem\": {:.10g}, "
            "\"intrusions\": {:.10g}, \"intrusions_sem\": {:.10g}, \"drift_deg\": {:.10g}, "
            "\"drift_deg_sem\": {:.10g}, \"reward_best100\": {}, \"intrusions_best100\": {}, "
            "\"drift_deg_best100\": {}, \"agent_steps_per_s\": {:.1f}}}\n",
            f->policy, sim::ProfileName(params.profile), params.num_aircraft, seed,
            r.episodes.size(), sr.mean, sr.sem, si.mean, si.sem, sd.mean, sd.sem,
            JsonNumberOrNull(sr.best), JsonNumberOrNull(si.best), JsonNumberOrNull(sd.best),
            r.agent_steps_per_s);
      } else {
        std::cout << fmt::format(
            "policy {}, profile {}, {} aircraft, {} episodes, seed {}\n"
            "{:<12}{:>10} {:>9}  {:>18}\n"
            "{:<12}{:10.4f} {:9.4f}  {}\n{:<12}{:10.4f} {:9.4f}  {}\n{:<12}{:10.4f} {:9.4f}  {}\n"
            "{:.0f} agent-steps/s\n",
            f->policy, sim::ProfileName(params.profile), params.num_aircraft, r.episodes.size(),
            seed, "", "mean", "s.e.", "best100 (episode)", "reward", sr.mean, sr.sem,
            FormatBest(sr.best), "intrusions", si.mean, si.sem, FormatBest(si.best),
            "drift_deg", sd.mean, sd.sem, FormatBest(sd.best), r.agent_steps_per_s);
        if (!sr.best.valid) std::cout << "(best100 needs at least 100 episodes)\n";
      }
      return 0;
    };
  });
}

void AddRenderCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand("render", "Draw a scenario (PNG or SVG)");
  auto common = AddCommonOptions(cmd);
  struct Flags : SimFlags {
    int steps = 0;
    std::string policy = "no-drift";
    std::string out;
  };
  auto f = std::make_shared<Flags>();
  AddSimFlags(cmd, f.get());
  cmd->add_option("--steps", f->steps, "Also draw the trajectories of this many steps")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  cmd->add_option("--policy", f->policy, "Policy for the trajectories: no-drift or random")
      ->capture_default_str();
  cmd->add_option("--out", f->out, "Output file, .png or .svg")->required();
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      const pb::Config config = Prepare(*common, f->Overrides(), false);
      const sim::EnvParams params = sim::ResolveEnvParams(config.env());
      const uint64_t seed = config.run().seed();
      auto policy = sim::MakeReferencePolicy(f->policy, PolicySeed(seed));
      sim::Env env(params, sim::EnvSeed(seed, 0, 0));
      env.Reset();
      const sim::Scene initial = env.scene();
      std::vector<sim::Scene> trajectory;
      std::vector<double> actions(static_cast<size_t>(2 * params.num_aircraft));
      for (int t = 0; t < f->steps; ++t) {
        if (env.done()) break;
        policy->Act(env.scene(), env.kinematics(), actions);
        env.Step(actions);
        trajectory.push_back(env.scene());
      }
      sim::RenderOptions options;
      options.title = fmt::format("seed {}, profile {}, {} aircraft, {:.0f} km^2{}", seed,
                                  sim::ProfileName(params.profile), params.num_aircraft,
                                  sim::Area(initial.airspace) / 1e6,
                                  trajectory.empty() ? std::string()
                                                     : fmt::format(", {} steps of {}",
                                                                   trajectory.size(), f->policy));
      sim::RenderScene(params, initial, trajectory, options, f->out);
      log::Get("render")->info("wrote {}", f->out);
      return 0;
    };
  });
}

void AddNormstatsCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand(
      "normstats", "Estimate observation normalisation statistics under the random policy");
  auto common = AddCommonOptions(cmd);
  struct Flags : SimFlags {
    int64_t steps = 50000;
    std::string out;
  };
  auto f = std::make_shared<Flags>();
  AddSimFlags(cmd, f.get());
  cmd->add_option("--steps", f->steps, "Environment steps to sample")
      ->check(CLI::Range(int64_t{1}, int64_t{1000000000}))
      ->capture_default_str();
  cmd->add_option("--out", f->out, "Output file (NormStats text format)")->required();
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      const pb::Config config = Prepare(*common, f->Overrides(), false);
      const sim::EnvParams params = sim::ResolveEnvParams(config.env());
      const uint64_t seed = config.run().seed();
      sim::RandomPolicy policy(PolicySeed(seed));
      sim::Env env(params, sim::EnvSeed(seed, 0, 0));
      sim::NormStatsEstimator estimator(params);
      std::vector<double> actions(static_cast<size_t>(2 * params.num_aircraft));
      auto logger = log::Get("normstats");
      const auto start = std::chrono::steady_clock::now();
      auto last = start;
      for (int64_t t = 0; t < f->steps; ++t) {
        if (t == 0 || env.done()) env.Reset();
        estimator.Add(env.scene(), env.kinematics());
        policy.Act(env.scene(), env.kinematics(), actions);
        env.Step(actions);
        const auto now = std::chrono::steady_clock::now();
        if (now - last >= std::chrono::seconds(1)) {
          last = now;
          const double s = std::chrono::duration<double>(now - start).count();
          logger->info("step {}/{}, {:.0f} steps/s, ETA {:.0f} s", t + 1, f->steps, (t + 1) / s,
                       s / (t + 1) * (f->steps - t - 1));
        }
      }
      sim::WriteNormStatsFile(estimator.Finish(f->steps, seed), f->out);
      logger->info("wrote {} ({} steps, profile {})", f->out, f->steps,
                   sim::ProfileName(params.profile));
      return 0;
    };
  });
}

}  // namespace skysep::cli
