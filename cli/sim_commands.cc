// eval, render and normstats: the simulator's subcommands.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "actor/trajectory.h"
#include "cli/commands.h"
#include "evaluation/evaluation.h"
#include "common/seeds.h"
#include "common/error.h"
#include "common/log.h"
#include "common/sim/env.h"
#include "common/sim/normalization.h"
#include "common/sim/reference_policies.h"
#include "common/sim/render.h"
#include "common/sim/rng.h"
#include "monitor/run_state.h"

namespace skysep::cli {

using evaluation::BuildPolicy;
using evaluation::ParsePolicy;
using evaluation::PolicyLabel;
using evaluation::PolicySpec;

std::vector<std::string> SimFlags::Overrides() const {
  std::vector<std::string> o;
  if (!profile.empty()) o.push_back("env.profile=" + profile);
  if (aircraft != 0) {  // also over a mixed-traffic range (a checkpoint's): exactly N
    for (const char* f : {"env.num_aircraft_min=", "env.num_aircraft_max=", "env.num_aircraft="}) {
      o.push_back(f + std::to_string(aircraft));
    }
  }
  if (seed >= 0) o.push_back("run.seed=" + std::to_string(seed));
  return o;
}

void AddSimFlags(CLI::App* cmd, SimFlags* f) {
  cmd->add_option("--profile", f->profile, "paper or atcenv (= --set env.profile=...)")
      ->check(CLI::IsMember({"paper", "atcenv"}, CLI::ignore_case));
  cmd->add_option("--aircraft", f->aircraft, "Aircraft per scenario (= --set env.num_aircraft=N)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", f->seed, "Master seed (= --set run.seed=S)")
      ->check(CLI::NonNegativeNumber);
}

void AddRenderCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand("render",
                                      "Draw a scenario (PNG or SVG), or save its "
                                      "trajectories for the dashboard (JSON)");
  auto common = AddCommonOptions(cmd);
  struct Flags : SimFlags {
    int steps = 0;
    std::string policy = "no-drift";
    std::string out;
    bool deterministic = false;
  };
  auto f = std::make_shared<Flags>();
  AddSimFlags(cmd, f.get());
  cmd->add_option("--steps", f->steps, "Also draw the trajectories of this many steps")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  cmd->add_option("--policy", f->policy,
                  "Policy for the trajectories: no-drift, random, mvp, mvp:SECONDS[:MARGIN], "
                  "mvp:bluesky or checkpoint:DIR")
      ->capture_default_str();
  cmd->add_flag("--deterministic", f->deterministic,
                "Checkpoint policies: act with the mean action instead of sampling");
  cmd->add_option("--out", f->out,
                  "Output file: .png or .svg, or .json for the dashboard's airspace view "
                  "(monitor --http; the whole episode unless --steps says fewer)")
      ->required();
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      RefuseNonSimulationOverrides(*common, "render");
      const PolicySpec spec = ParsePolicy(f->policy);
      const pb::Config config = Prepare(*common, f->Overrides(), spec.trained,
                                        spec.trained ? &spec.config : nullptr, /*training=*/false);
      const sim::EnvParams params = sim::ResolveEnvParams(config.env());
      const uint64_t seed = config.run().seed();
      auto built = BuildPolicy(spec, params, seeds::EvalPolicy(seed), f->deterministic);
      sim::Policy* policy = built->policy();
      sim::Env env(params, sim::EnvSeed(seed, 0, 0));
      env.Reset();
      policy->BeginEpisode(env.scene());
      const sim::Scene initial = env.scene();
      std::vector<sim::Scene> trajectory;
      std::vector<double> actions(static_cast<size_t>(2 * params.num_aircraft));
      const bool json = f->out.size() > 5 && f->out.substr(f->out.size() - 5) == ".json";
      const int steps = json && f->steps == 0 ? params.episode_steps : f->steps;
      for (int t = 0; t < steps; ++t) {
        if (env.done()) break;
        policy->Act(env.scene(), env.kinematics(), actions);
        env.Step(actions);
        trajectory.push_back(env.scene());
      }
      sim::RenderOptions options;
      options.title = fmt::format(
          "seed {}, profile {}, {} aircraft, {:.0f} km^2{}", seed, sim::ProfileName(params.profile),
          params.num_aircraft, sim::Area(initial.airspace) / 1e6,
          trajectory.empty() ? std::string()
                             : fmt::format(", {} steps of {}", trajectory.size(),
                                           PolicyLabel(spec, f->deterministic)));
      if (json) {
        std::vector<sim::Scene> states{initial};
        states.insert(states.end(), trajectory.begin(), trajectory.end());
        pb::EpisodeTrajectory t = actor::MakeTrajectory(params, states, env.episode_metrics());
        std::ofstream out(f->out, std::ios::trunc);
        out << monitor::TrajectoryJson(t) << "\n";
        if (!out) throw Error(ErrorCode::kIo, "--out = '" + f->out + "': cannot write");
      } else {
        sim::RenderScene(params, initial, trajectory, options, f->out);
      }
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
      const pb::Config config =
          Prepare(*common, f->Overrides(), false, nullptr, /*training=*/false);
      const sim::EnvParams params = sim::ResolveEnvParams(config.env());
      const uint64_t seed = config.run().seed();
      sim::RandomPolicy policy(seeds::EvalPolicy(seed));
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
