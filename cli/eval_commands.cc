// eval and sweep: frozen policies on fixed scenario sets (cli/evaluation.h).
#include <iostream>

#include "cli/commands.h"
#include "cli/evaluation.h"
#include "cli/sweep.h"
#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/sim/params.h"

namespace skysep::cli {
namespace {

std::vector<PolicySpec> ParsePolicies(const std::vector<std::string>& names) {
  if (names.empty()) throw Error(ErrorCode::kInvalidArgument, "--policy: name at least one policy");
  std::vector<PolicySpec> specs;
  for (const auto& n : names) specs.push_back(ParsePolicy(n));
  return specs;
}

// The first checkpoint's config is the base of the scenario set: the env it was trained on.
const pb::Config* BaseConfig(const std::vector<PolicySpec>& specs) {
  for (const auto& s : specs) {
    if (s.trained) return &s.config;
  }
  return nullptr;
}

bool AnyTrained(const std::vector<PolicySpec>& specs) { return BaseConfig(specs) != nullptr; }

void AddPolicyOption(CLI::App* cmd, std::vector<std::string>* policies) {
  cmd->add_option("--policy", *policies,
                  "no-drift, random, mvp (look-ahead 300 s), mvp:SECONDS or checkpoint:DIR, "
                  "optionally LABEL=POLICY; repeat or separate with commas to compare policies "
                  "on the same scenarios")
      ->delimiter(',')
      ->capture_default_str();
}

}  // namespace

void AddEvalCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand(
      "eval", "Evaluate policies on one fixed scenario set, paired against the first");
  auto common = AddCommonOptions(cmd);
  struct Flags : SimFlags {
    std::vector<std::string> policies = {"no-drift"};
    int episodes = 100;
    bool json = false;
    bool per_episode = false;
    std::string scenarios_csv;
    bool deterministic = false;
  };
  auto f = std::make_shared<Flags>();
  AddPolicyOption(cmd, &f->policies);
  cmd->add_option("--episodes", f->episodes, "Scenarios in the set (with --seed, they define it)")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  AddSimFlags(cmd, f.get());
  cmd->add_flag("--deterministic", f->deterministic,
                "Checkpoint policies: act with the mean action instead of sampling");
  cmd->add_flag("--json", f->json, "Print one JSON object instead of tables");
  cmd->add_flag("--per-episode", f->per_episode,
                "With --json: each policy also lists every scenario's measures (per_episode)");
  cmd->add_option("--scenarios-csv", f->scenarios_csv,
                  "Also write one row per policy and scenario (every measure) to this CSV file");
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      RefuseNonSimulationOverrides(*common, "eval");
      if (f->per_episode && !f->json) {
        throw Error(ErrorCode::kInvalidArgument, "--per-episode: needs --json (or use --scenarios-csv FILE)");
      }
      const std::vector<PolicySpec> specs = ParsePolicies(f->policies);
      const pb::Config config = Prepare(*common, f->Overrides(), AnyTrained(specs),
                                        BaseConfig(specs), /*training=*/false);
      ScenarioSet set;
      set.params = sim::ResolveEnvParams(config.env());
      set.seed = config.run().seed();
      set.episodes = f->episodes;
      log::Get("eval")->info("scenario set: {}", set.Describe());
      const std::vector<PolicyRun> runs = EvaluatePolicies(specs, set, f->deterministic, "eval");
      if (!f->scenarios_csv.empty()) WriteFileAtomic(f->scenarios_csv, ScenarioRowsCsv(runs));
      std::cout << (f->json ? EvalJson(set, runs, f->per_episode) : EvalTable(set, runs));
      return 0;
    };
  });
}

void AddSweepCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand(
      "sweep", "Evaluate policies across traffic: aircraft counts at the training density, and "
               "airspace densities");
  auto common = AddCommonOptions(cmd);
  struct Flags {
    std::vector<std::string> policies = {"no-drift", "mvp"};
    std::vector<int> aircraft = {5, 10, 20, 40, 80};
    std::vector<double> density;
    int episodes = 100;
    std::string out;
    std::string profile;
    int64_t seed = -1;
    bool deterministic = false;
  };
  auto f = std::make_shared<Flags>();
  AddPolicyOption(cmd, &f->policies);
  cmd->add_option("--aircraft", f->aircraft,
                  "Aircraft counts, each at the base density (the base config's aircraft per "
                  "area: the training density for a checkpoint)")
      ->delimiter(',')
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  cmd->add_option("--density", f->density,
                  "Also: densities relative to the base (0.5 = twice the area), at the base "
                  "aircraft count")
      ->delimiter(',')
      ->check(CLI::Range(0.01, 100.0));
  cmd->add_option("--episodes", f->episodes, "Scenarios per cell")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  cmd->add_option("--out", f->out, "Directory for sweep.csv, sweep.md and the plots")->required();
  cmd->add_option("--profile", f->profile, "paper or atcenv (= --set env.profile=...)")
      ->check(CLI::IsMember({"paper", "atcenv"}, CLI::ignore_case));
  cmd->add_option("--seed", f->seed, "Seed of every cell's scenario set (= --set run.seed=S)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--deterministic", f->deterministic,
                "Checkpoint policies: act with the mean action instead of sampling");
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      RefuseNonSimulationOverrides(*common, "sweep");
      const std::vector<PolicySpec> specs = ParsePolicies(f->policies);
      std::vector<std::string> extra;
      if (!f->profile.empty()) extra.push_back("env.profile=" + f->profile);
      if (f->seed >= 0) extra.push_back("run.seed=" + std::to_string(f->seed));
      const pb::Config base = Prepare(*common, extra, AnyTrained(specs), BaseConfig(specs),
                                      /*training=*/false);
      SweepPlan plan;
      plan.base = base;
      plan.aircraft = f->aircraft;
      plan.density = f->density;
      plan.episodes = f->episodes;
      plan.deterministic = f->deterministic;
      RunSweep(specs, plan, f->out);
      return 0;
    };
  });
}

}  // namespace skysep::cli
