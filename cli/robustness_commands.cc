// stress and frontier: policies under the robustness suite (evaluation/stress.h) and against
// MVP's whole grid at each traffic level (evaluation/frontier.h).
#include <algorithm>
#include <filesystem>
#include <iostream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli/commands.h"
#include "cli/eval_flags.h"
#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/sim/params.h"
#include "evaluation/frontier.h"
#include "evaluation/stress.h"

namespace skysep::cli {

using evaluation::PolicySpec;
using evaluation::ScenarioSet;

// stress: the robustness suite (evaluation/stress.h).
void AddStressCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand(
      "stress",
      "The robustness suite: every policy under observation noise, action delay, "
      "non-cooperative traffic, super-conflicts and higher density, with the tails");
  auto common = AddCommonOptions(cmd);
  struct Flags : SimFlags {
    std::vector<std::string> policies;
    std::vector<std::string> conditions = {"all"};
    int episodes = 100;
    double nmac_radius_m = 150;
    bool deterministic = false;
    std::string out;
  };
  auto f = std::make_shared<Flags>();
  f->seed = 1000;
  AddPolicyOption(cmd, &f->policies);
  cmd->get_option("--policy")->required();
  cmd->add_option("--conditions", f->conditions,
                  "nominal, noise:SIGMA (position error SIGMA x S, velocity error SIGMA x S per "
                  "minute), delay:STEPS, noncoop:FRACTION, super:N, density:FACTOR, or all (" +
                      fmt::format("{}", fmt::join(evaluation::DefaultStressConditions(), " ")) +
                      ")")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--episodes", f->episodes, "Scenarios per condition")
      ->check(CLI::Range(2, 100000000))
      ->capture_default_str();
  cmd->add_option("--nmac-radius", f->nmac_radius_m,
                  "Near mid-air collision radius, metres (capped at the separation)")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
  cmd->add_flag("--deterministic", f->deterministic,
                "Checkpoint policies: act with the mean action instead of sampling");
  cmd->add_option("--out", f->out,
                  "Directory for stress.md, stress_summary.csv, stress_rows.csv and stress.png")
      ->required();
  AddSimFlags(cmd, f.get());
  cmd->get_option("--seed")->description(
      "Seed of the scenario set (default 1000: the held-out set)");
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      RefuseNonSimulationOverrides(*common, "stress");
      const std::vector<evaluation::StressCondition> conditions =
          evaluation::ParseStressConditions(f->conditions);
      std::vector<PolicySpec> specs = ParsePolicies(f->policies);
      const pb::Config config = Prepare(*common, f->Overrides(), AnyTrained(specs),
                                        BaseConfig(specs), /*training=*/false);
      ScenarioSet set;
      set.params = sim::ResolveEnvParams(config.env());
      set.params.nmac_radius_m = f->nmac_radius_m;
      set.seed = config.run().seed();
      set.episodes = f->episodes;
      log::Get("stress")->info("{} conditions x {} policies on {}", conditions.size(), specs.size(),
                               set.Describe());
      const auto results =
          evaluation::RunStress(specs, set, conditions, f->deterministic, "stress");
      std::filesystem::create_directories(f->out);
      const std::string md = fmt::format(
          "# skysep stress\n\nEach condition applied identically to every policy on the same "
          "scenarios; paired against {}. LoS events p99: the 99th percentile of per-episode "
          "loss-of-separation events; min sep p1 / p5: the 1st and 5th percentiles of each "
          "episode's minimum separation; NMAC: pairs closer than {:g} m.\n\n{}",
          results.front().runs.front().label, std::min(f->nmac_radius_m, set.params.separation_m),
          evaluation::StressTable(results));
      WriteFileAtomic(f->out + "/stress.md", md);
      WriteFileAtomic(f->out + "/stress_rows.csv", evaluation::StressRowsCsv(results));
      WriteFileAtomic(f->out + "/stress_summary.csv", evaluation::StressSummaryCsv(results));
      evaluation::PlotStress(f->out);
      std::cout << md;
      return 0;
    };
  });
}

// frontier: every policy against MVP's grid at each aircraft count.
void AddFrontierCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand(
      "frontier",
      "Safety against efficiency at each aircraft count: every policy against MVP's whole grid "
      "of look-ahead and margin, paired against the MVP tuned for that count");
  auto common = AddCommonOptions(cmd);
  struct Flags {
    std::vector<std::string> policies;
    std::vector<int> aircraft = {20};
    std::vector<int> episodes = {100};
    std::vector<double> lookahead = {120, 300, 600, 1800, 3600};
    std::vector<double> margin = {1.0, 1.1, 1.2, 1.5};
    std::string tuned, out, profile;
    int64_t seed = 1000;
    double nmac_radius_m = 150;
    int64_t attention_k = -1;
  };
  auto f = std::make_shared<Flags>();
  AddPolicyOption(cmd, &f->policies);
  cmd->add_option("--tuned-mvp", f->tuned,
                  "tuned.csv of skysep tune-mvp --aircraft ...: the MVP chosen on the validation "
                  "set for each count (required: the held-out set never chooses it)")
      ->required();
  AddAttentionKOption(cmd, &f->attention_k);
  cmd->add_option("--aircraft", f->aircraft,
                  "Aircraft counts, each at the base density (area grows with N)")
      ->delimiter(',')
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  cmd->add_option("--episodes", f->episodes, "Scenarios per count: one value, or one per count")
      ->delimiter(',')
      ->check(CLI::Range(2, 100000000))
      ->capture_default_str();
  cmd->add_option("--lookahead", f->lookahead, "MVP grid: look-ahead times, seconds")
      ->delimiter(',')
      ->check(CLI::Range(1e-3, 1e6))
      ->capture_default_str();
  cmd->add_option("--margin", f->margin, "MVP grid: margins (x S)")
      ->delimiter(',')
      ->check(CLI::Range(1.0, 3.0))
      ->capture_default_str();
  cmd->add_option("--nmac-radius", f->nmac_radius_m,
                  "Near mid-air collision radius, metres (capped at the separation)")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--profile", f->profile, "paper or atcenv (= --set env.profile=...)")
      ->check(CLI::IsMember({"paper", "atcenv"}, CLI::ignore_case));
  cmd->add_option("--seed", f->seed, "Seed of the scenario sets (default 1000: the held-out set)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--out", f->out,
                  "Directory for frontier.md, frontier.csv, frontier_rows.csv and "
                  "frontier_N<n>.png")
      ->required();
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      RefuseNonSimulationOverrides(*common, "frontier");
      std::vector<PolicySpec> specs;
      if (!f->policies.empty()) specs = ParsePolicies(f->policies);
      if (f->attention_k >= 0) evaluation::SetAttentionK(f->attention_k, &specs);
      std::vector<std::string> extra = {"run.seed=" + std::to_string(f->seed)};
      if (!f->profile.empty()) extra.push_back("env.profile=" + f->profile);
      evaluation::FrontierPlan plan;
      plan.base = Prepare(*common, extra, AnyTrained(specs), BaseConfig(specs),
                          /*training=*/false);
      plan.aircraft = f->aircraft;
      plan.tuned = evaluation::ReadTunedMvpCsv(f->tuned);
      plan.tuned_path = f->tuned;
      plan.lookahead = f->lookahead;
      plan.margin = f->margin;
      plan.episodes = f->episodes;
      plan.seed = plan.base.run().seed();
      plan.nmac_radius_m = f->nmac_radius_m;
      const auto levels = evaluation::RunFrontier(specs, plan);
      std::filesystem::create_directories(f->out);
      const std::string md = fmt::format(
          "# skysep frontier\n\nLoS events per aircraft-hour against extra path, 95 % t "
          "intervals over scenarios; paired against the MVP tuned for each count on the "
          "validation set ({}). Every policy acts deterministically. The verdict compares "
          "means with MVP's grid ({} look-ahead x {} margin settings): dominated (some MVP "
          "setting has no more of either and less of one), dominates the tuned MVP (no more of "
          "either), or trades.\n\n{}",
          f->tuned, f->lookahead.size(), f->margin.size(), evaluation::FrontierMarkdown(levels));
      WriteFileAtomic(f->out + "/frontier.md", md);
      WriteFileAtomic(f->out + "/frontier.csv", evaluation::FrontierCsv(levels));
      WriteFileAtomic(f->out + "/frontier_rows.csv", evaluation::FrontierRowsCsv(levels));
      evaluation::PlotFrontier(f->out);
      std::cout << md;
      return 0;
    };
  });
}

}  // namespace skysep::cli
