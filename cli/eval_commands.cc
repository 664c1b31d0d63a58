// eval and sweep: frozen policies on fixed scenario sets (evaluation/evaluation.h).
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string_view>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli/commands.h"
#include "cli/eval_flags.h"
#include "cli/scenarios.h"
#include "evaluation/evaluation.h"
#include "evaluation/frontier.h"
#include "evaluation/stress.h"
#include "evaluation/sweep.h"
#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/sim/params.h"
#include "common/sim/reference_policies.h"
#include "common/stats.h"

namespace skysep::cli {

using evaluation::EvalJson;
using evaluation::EvalMeasure;
using evaluation::EvalTable;
using evaluation::EvaluatePolicies;
using evaluation::Measures;
using evaluation::ParsePolicy;
using evaluation::PolicyRun;
using evaluation::PolicySpec;
using evaluation::RunSweep;
using evaluation::ScenarioRowsCsv;
using evaluation::ScenarioSet;
using evaluation::SetAttentionK;
using evaluation::SweepPlan;
using evaluation::Values;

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
                  "no-drift, random, mvp (the authors' MVP: look-ahead 300 s), mvp:SECONDS, "
                  "mvp:SECONDS:MARGIN, mvp:bluesky (BlueSky's own MVP), mvp:bluesky-params "
                  "(the authors' MVP with BlueSky's values) or checkpoint:DIR, "
                  "optionally LABEL=POLICY; repeat or separate with commas to compare policies "
                  "on the same scenarios")
      ->delimiter(',')
      ->capture_default_str();
}

void AddAttentionKOption(CLI::App* cmd, int64_t* k) {
  cmd->add_option("--attention-k", *k,
                  "Trained transformer and rel-gru policies read only their K nearest other "
                  "aircraft (0 = all; default: as trained)")
      ->check(CLI::Range(0, 4096));
}

namespace {

// The candidates ranked by mean LoS events per aircraft-hour (then intrusions, then extra path),
// each with its paired difference in LoS rate against the authors' MVP (runs[0]).
// Returns the best candidate's label.
std::string WriteTuneOutputs(const ScenarioSet& set, const std::vector<PolicyRun>& runs,
                             const std::string& out_dir, std::ostream& out) {
  const auto mean_of = [](const PolicyRun& r, const char* key) {
    for (const EvalMeasure& m : Measures()) {
      if (std::string_view(m.key) == key) return TInterval(Values(r, m)).mean;
    }
    SKYSEP_CHECK(false, "unknown measure");
    return 0.0;
  };
  std::vector<size_t> order(runs.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    for (const char* key : {"los_per_aircraft_hour", "intrusions", "extra_path_pct"}) {
      const double x = mean_of(runs[a], key), y = mean_of(runs[b], key);
      if (x != y) return x < y;
    }
    return false;
  });
  const EvalMeasure* los = nullptr;
  for (const EvalMeasure& m : Measures()) {
    if (std::string_view(m.key) == "los_per_aircraft_hour") los = &m;
  }
  std::string md = "validation set: " + set.Describe() + "\n\n";
  md +=
      "| rank | policy | LoS / ac-hour | vs the authors' MVP (95 % paired t) | intrusions | "
      "min sep p5 (x S) | extra path % | drift deg |\n|---|---|---|---|---|---|---|---|\n";
  std::string csv =
      "rank,policy,los_per_aircraft_hour,los_diff_vs_authors,los_diff_ci_low,"
      "los_diff_ci_high,intrusions,min_separation_p5_frac,extra_path_pct,drift_deg\n";
  for (size_t r = 0; r < order.size(); ++r) {
    const PolicyRun& run = runs[order[r]];
    const MeanInterval d = PairedTInterval(Values(run, *los), Values(runs[0], *los));
    std::vector<double> min_sep;
    for (const auto& e : run.episodes) min_sep.push_back(e.safety.min_separation_frac());
    const double p5 = Quantile(min_sep, 0.05);
    md += fmt::format(
        "| {} | {} | {:.4f} | {:+.4f} [{:+.4f}, {:+.4f}] | {:.4f} | {:.3f} | {:.2f} | {:.2f} |\n",
        r + 1, run.label, mean_of(run, "los_per_aircraft_hour"), d.mean, d.low, d.high,
        mean_of(run, "intrusions"), p5, mean_of(run, "extra_path_pct"), mean_of(run, "drift_deg"));
    csv += fmt::format("{},{},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g}\n", r + 1,
                       run.label, mean_of(run, "los_per_aircraft_hour"), d.mean, d.low, d.high,
                       mean_of(run, "intrusions"), p5, mean_of(run, "extra_path_pct"),
                       mean_of(run, "drift_deg"));
  }
  const PolicyRun& best = runs[order[0]];
  md += fmt::format("\nbest: {} ({:.4f} LoS events per aircraft-hour; the authors' MVP: {:.4f})\n",
                    best.label, mean_of(best, "los_per_aircraft_hour"),
                    mean_of(runs[0], "los_per_aircraft_hour"));
  out << md;
  if (!out_dir.empty()) {
    std::filesystem::create_directories(out_dir);
    WriteFileAtomic(out_dir + "/tune.csv", csv);
    WriteFileAtomic(out_dir + "/tune.md", "# skysep tune-mvp\n\n" + md);
  }
  return best.label;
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
    std::string scenarios_csv, scenarios, origin;
    bool deterministic = false;
    int64_t attention_k = -1;
  };
  auto f = std::make_shared<Flags>();
  AddPolicyOption(cmd, &f->policies);
  CLI::Option* episodes = cmd->add_option("--episodes", f->episodes,
                                          "Scenarios in the set (with --seed, they define it)")
                              ->check(CLI::Range(1, 100000000))
                              ->capture_default_str();
  AddSimFlags(cmd, f.get());
  cmd->add_option("--scenarios", f->scenarios,
                  "Fly BlueSky scenario files instead: a .scn file or a directory of them (in "
                  "name order; skysep scenarios import shows what they hold)")
      ->excludes(episodes);
  cmd->add_option("--origin", f->origin,
                  "With --scenarios: LAT,LON of skysep's x = y = 0 (default: each file's "
                  "skysep-origin comment, else its aircraft's mean position)");
  cmd->add_flag("--deterministic", f->deterministic,
                "Checkpoint policies: act with the mean action instead of sampling");
  AddAttentionKOption(cmd, &f->attention_k);
  cmd->add_flag("--json", f->json, "Print one JSON object instead of tables");
  cmd->add_flag("--per-episode", f->per_episode,
                "With --json: each policy also lists every scenario's measures (per_episode)");
  cmd->add_option("--scenarios-csv", f->scenarios_csv,
                  "Also write one row per policy and scenario (every measure) to this CSV file");
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      RefuseNonSimulationOverrides(*common, "eval");
      if (f->per_episode && !f->json) {
        throw Error(ErrorCode::kInvalidArgument,
                    "--per-episode: needs --json (or use --scenarios-csv FILE)");
      }
      std::vector<PolicySpec> specs = ParsePolicies(f->policies);
      if (f->attention_k >= 0) SetAttentionK(f->attention_k, &specs);
      const pb::Config config = Prepare(*common, f->Overrides(), AnyTrained(specs),
                                        BaseConfig(specs), /*training=*/false);
      if (!f->origin.empty() && f->scenarios.empty()) {
        throw Error(ErrorCode::kInvalidArgument, "--origin: needs --scenarios");
      }
      ScenarioSet set;
      if (!f->scenarios.empty()) {
        if (f->aircraft != 0) {
          throw Error(ErrorCode::kInvalidArgument,
                      "--aircraft: the files of --scenarios decide the aircraft");
        }
        set = ImportedSet(f->scenarios, f->origin, sim::ResolveEnvParams(config.env()),
                          config.run().seed());
      } else {
        set.params = sim::ResolveEnvParams(config.env());
        set.seed = config.run().seed();
        set.episodes = f->episodes;
      }
      log::Get("eval")->info("scenario set: {}", set.Describe());
      const std::vector<PolicyRun> runs = EvaluatePolicies(specs, set, f->deterministic, "eval");
      if (!f->scenarios_csv.empty()) WriteFileAtomic(f->scenarios_csv, ScenarioRowsCsv(runs));
      std::cout << (f->json ? EvalJson(set, runs, f->per_episode) : EvalTable(set, runs));
      return 0;
    };
  });
}

// tune-mvp: MVP's look-ahead and margin chosen on a validation scenario set, per aircraft count.
void AddTuneMvpCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand(
      "tune-mvp",
      "Choose MVP's look-ahead and margin on a validation scenario set: the fewest "
      "LoS events per aircraft-hour, at each aircraft count");
  auto common = AddCommonOptions(cmd);
  struct Flags {
    std::vector<double> lookahead = {60, 120, 300, 600, 900, 1200, 1800, 3600};
    std::vector<double> margin = {1.0, 1.05, 1.1, 1.15, 1.2, 1.3, 1.5};
    std::vector<int> episodes = {200};
    std::vector<int> aircraft;
    std::string out, profile;
    int64_t seed = 2000;
  };
  auto f = std::make_shared<Flags>();
  cmd->add_option("--lookahead", f->lookahead, "Look-ahead times to try, seconds")
      ->delimiter(',')
      ->check(CLI::Range(1e-3, 1e6))
      ->capture_default_str();
  cmd->add_option("--margin", f->margin, "Margins to try (x S, on detection and resolution)")
      ->delimiter(',')
      ->check(CLI::Range(1.0, 3.0))
      ->capture_default_str();
  cmd->add_option("--aircraft", f->aircraft,
                  "Aircraft counts, each tuned on its own at the base density (area grows with "
                  "N, as sweep's cells); default: the config's count")
      ->delimiter(',')
      ->check(CLI::Range(2, 1000));
  cmd->add_option("--episodes", f->episodes,
                  "Scenarios in the validation set: one value, or one per --aircraft count")
      ->delimiter(',')
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  cmd->add_option("--out", f->out,
                  "Also write tune.csv (every candidate), tune.md (under n<N>/ for several "
                  "counts) and tuned.csv (the choice per count, what frontier reads) here");
  cmd->add_option("--profile", f->profile, "paper or atcenv (= --set env.profile=...)")
      ->check(CLI::IsMember({"paper", "atcenv"}, CLI::ignore_case));
  cmd->add_option("--seed", f->seed,
                  "Seed of the validation set (default 2000: apart from the held-out set's 1000 "
                  "and from training seeds)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      RefuseNonSimulationOverrides(*common, "tune-mvp");
      std::vector<std::string> extra = {"run.seed=" + std::to_string(f->seed)};
      if (!f->profile.empty()) extra.push_back("env.profile=" + f->profile);
      const pb::Config config =
          Prepare(*common, extra, /*uses_torch=*/false, nullptr, /*training=*/false);
      const std::vector<int> counts =
          f->aircraft.empty() ? std::vector<int>{config.env().num_aircraft()} : f->aircraft;
      if (f->episodes.size() != 1 && f->episodes.size() != counts.size()) {
        throw Error(ErrorCode::kInvalidArgument,
                    fmt::format("--episodes: {} values for {} aircraft counts (give one, or one "
                                "per count)",
                                f->episodes.size(), counts.size()));
      }
      auto logger = log::Get("tune-mvp");
      std::vector<evaluation::TunedMvp> tuned;
      for (size_t c = 0; c < counts.size(); ++c) {
        ScenarioSet set;
        set.params = evaluation::ParamsAtCount(config, counts[c]);
        set.seed = config.run().seed();
        set.episodes = f->episodes.size() == 1 ? f->episodes[0] : f->episodes[c];
        // The authors' MVP first (what every candidate is paired against), BlueSky's next.
        std::vector<PolicySpec> specs = {ParsePolicy("mvp"), ParsePolicy("mvp:bluesky")};
        for (const std::string& g : evaluation::MvpGridNames(f->lookahead, f->margin)) {
          specs.push_back(ParsePolicy(g));
        }
        logger->info("{} aircraft ({}/{}): validation set {}; {} candidates", counts[c], c + 1,
                     counts.size(), set.Describe(), specs.size());
        const std::vector<PolicyRun> runs = EvaluatePolicies(specs, set, true, "tune-mvp");
        const std::string dir = f->out.empty() || counts.size() == 1
                                    ? f->out
                                    : f->out + "/n" + std::to_string(counts[c]);
        const std::string best = WriteTuneOutputs(set, runs, dir, std::cout);
        evaluation::TunedMvp row;
        row.aircraft = counts[c];
        row.area_km2 = set.params.area_m2 / 1e6;
        row.policy = best;
        row.episodes = set.episodes;
        row.seed = set.seed;
        for (const PolicyRun& r : runs) {
          if (r.label != best) continue;
          double sum = 0;
          for (const auto& e : r.episodes) sum += e.safety.los_per_aircraft_hour();
          row.los_per_aircraft_hour = sum / static_cast<double>(r.episodes.size());
        }
        tuned.push_back(row);
        const auto edge = [](const std::vector<double>& grid, double v) {
          return grid.size() > 1 && (v == *std::min_element(grid.begin(), grid.end()) ||
                                     v == *std::max_element(grid.begin(), grid.end()));
        };
        if (const auto o = sim::ParseMvpName(best);
            o && best != "mvp" && best != "mvp:bluesky" &&
            (edge(f->lookahead, o->lookahead_s) || edge(f->margin, o->margin))) {
          logger->warn(
              "{} aircraft: the best candidate, {}, lies on an edge of the grid: widen "
              "--lookahead or --margin to see whether a better one lies beyond it",
              counts[c], best);
        }
      }
      if (!f->out.empty()) {
        WriteFileAtomic(f->out + "/tuned.csv", evaluation::TunedMvpCsv(tuned));
        logger->info("wrote {}/tuned.csv: the MVP tuned for each of {} aircraft counts", f->out,
                     tuned.size());
      }
      return 0;
    };
  });
}

void AddSweepCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand(
      "sweep",
      "Evaluate policies across traffic: aircraft counts at the training density, and "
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
    int64_t attention_k = -1;
    std::string tuned;
  };
  auto f = std::make_shared<Flags>();
  AddPolicyOption(cmd, &f->policies);
  cmd->add_option("--tuned-mvp", f->tuned,
                  "tuned.csv of skysep tune-mvp --aircraft ...: every cell also evaluates "
                  "\"tuned MVP\", the MVP tuned for its aircraft count, first");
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
  AddAttentionKOption(cmd, &f->attention_k);
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      RefuseNonSimulationOverrides(*common, "sweep");
      std::vector<PolicySpec> specs = ParsePolicies(f->policies);
      if (f->attention_k >= 0) SetAttentionK(f->attention_k, &specs);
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
      if (!f->tuned.empty()) {
        plan.tuned = evaluation::ReadTunedMvpCsv(f->tuned);
        plan.tuned_path = f->tuned;
      }
      RunSweep(specs, plan, f->out);
      return 0;
    };
  });
}

}  // namespace skysep::cli
