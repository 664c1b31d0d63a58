#include "evaluation/sweep.h"

#include <cmath>
#include <filesystem>

#include "evaluation/report.h"
#include "evaluation/sweep_plots_py.h"
#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"

namespace skysep::evaluation {
namespace {

namespace fs = std::filesystem;

std::string Num(double v) { return JsonNumber(v) == "null" ? "" : fmt::format("{:.6g}", v); }

// Rounding noise (an extra path of -1e-13 %) prints as 0.000, not -0.000.
double Clean(double v) { return std::abs(v) < 5e-4 ? 0.0 : v; }

// LoS events per pair-hour: per aircraft-hour x N / (N (N - 1) / 2), the same episodes'
// events over the pairs' flying time (N is fixed in a cell, so the interval scales alike). At a
// fixed density a resolver whose conflicts stay local keeps its per-aircraft rate as N grows,
// and its per-pair rate falls as 1 / N.
MeanInterval PerPairHour(const SweepRow& r) {
  MeanInterval v;
  for (size_t m = 0; m < Measures().size(); ++m) {
    if (std::string_view(Measures()[m].key) == "los_per_aircraft_hour") v = r.measures[m];
  }
  const double k = r.aircraft > 1 ? 2.0 / (r.aircraft - 1) : 0.0;
  v.mean *= k;
  v.low *= k;
  v.high *= k;
  v.sd *= k;
  return v;
}

}  // namespace

std::vector<SweepRow> RunSweep(const std::vector<PolicySpec>& specs, const SweepPlan& plan,
                               const std::string& out_dir) {
  auto logger = log::Get("sweep");
  const sim::EnvParams base = sim::ResolveEnvParams(plan.base.env());
  struct Cell {
    std::string kind;
    int n;
    double density;
  };
  std::vector<Cell> cells;
  for (int n : plan.aircraft) cells.push_back({"aircraft", n, 1.0});
  for (double d : plan.density) cells.push_back({"density", base.num_aircraft, d});
  if (cells.empty())
    throw Error(ErrorCode::kInvalidArgument,
                "--aircraft and --density are both empty: nothing to sweep");
  const auto tuned_for = [&](const Cell& cell) {
    return TunedFor(plan.tuned, cell.kind == "aircraft" ? cell.n : base.num_aircraft,
                    plan.tuned_path);
  };
  if (!plan.tuned.empty()) {
    for (const Cell& cell : cells) {  // every count, before any work
      RefuseValidationScenarios(tuned_for(cell), plan.base.run().seed(), plan.tuned_path);
    }
  }
  fs::create_directories(out_dir);
  std::vector<SweepRow> rows;
  for (size_t c = 0; c < cells.size(); ++c) {
    const Cell& cell = cells[c];
    std::vector<PolicySpec> cell_specs;
    if (!plan.tuned.empty()) {
      PolicySpec t = ParsePolicy(tuned_for(cell).policy);
      t.display = kTunedMvpLabel;
      cell_specs.push_back(t);
    }
    cell_specs.insert(cell_specs.end(), specs.begin(), specs.end());
    pb::EnvConfig env = plan.base.env();
    env.set_num_aircraft(cell.n);
    env.clear_num_aircraft_min();  // a mixed-traffic base: each cell has exactly its N
    env.clear_num_aircraft_max();
    env.set_airspace_area_m2(base.area_m2 * cell.n / base.num_aircraft / cell.density);
    ScenarioSet set;
    set.params = sim::ResolveEnvParams(env);
    set.seed = plan.base.run().seed();
    set.episodes = plan.episodes;
    logger->info("cell {}/{} ({} sweep): {}", c + 1, cells.size(), cell.kind, set.Describe());
    const std::vector<PolicyRun> runs =
        EvaluatePolicies(cell_specs, set, plan.deterministic, "sweep");
    for (const PolicyRun& r : runs) {
      SweepRow row;
      row.kind = cell.kind;
      row.aircraft = cell.n;
      row.density_rel = cell.density;
      row.area_km2 = set.params.area_m2 / 1e6;
      row.policy = r.label;
      row.episodes = static_cast<int>(r.episodes.size());
      for (const EvalMeasure& m : Measures()) row.measures.push_back(TInterval(Values(r, m)));
      rows.push_back(std::move(row));
    }
  }
  const fs::path dir(out_dir);
  WriteFileAtomic((dir / "sweep.csv").string(), SweepCsv(rows));
  WriteFileAtomic((dir / "sweep.md").string(), SweepMarkdown(rows, plan));
  RunPlotScript(kSweepPlotsPy, "plot_sweep", {(dir / "sweep.csv").string(), out_dir}, out_dir);
  logger->info("wrote {}: sweep.csv, sweep.md, sweep_aircraft.png{}", out_dir,
               plan.density.empty() ? "" : ", sweep_density.png");
  return rows;
}

std::string SweepCsv(const std::vector<SweepRow>& rows) {
  std::string s = "kind,aircraft,density_rel,aircraft_per_10k_km2,area_km2,policy,episodes";
  for (const EvalMeasure& m : Measures()) s += fmt::format(",{0},{0}_ci_low,{0}_ci_high", m.key);
  s += ",los_per_pair_hour,los_per_pair_hour_ci_low,los_per_pair_hour_ci_high\n";
  for (const SweepRow& r : rows) {
    std::string policy = r.policy;
    for (char& ch : policy) {
      if (ch == ',' || ch == '"') ch = ';';
    }
    s += fmt::format("{},{},{},{},{},{},{}", r.kind, r.aircraft, Num(r.density_rel),
                     Num(r.aircraft / (r.area_km2 / 1e4)), Num(r.area_km2), policy, r.episodes);
    for (const MeanInterval& m : r.measures) {
      s += fmt::format(",{},{},{}", Num(m.mean), Num(m.low), Num(m.high));
    }
    const MeanInterval pair = PerPairHour(r);
    s += fmt::format(",{},{},{}\n", Num(pair.mean), Num(pair.low), Num(pair.high));
  }
  return s;
}

std::string SweepMarkdown(const std::vector<SweepRow>& rows, const SweepPlan& plan) {
  const sim::EnvParams base = sim::ResolveEnvParams(plan.base.env());
  std::string s = fmt::format(
      "# Traffic sweep\n\n{} scenarios per cell (seed {}, {} profile); base: {} aircraft in "
      "{:.0f} km^2. Each cell: mean over its scenarios and a 95 % t interval. Aircraft cells "
      "keep the base density (area grows with N); density cells keep {} aircraft and shrink or "
      "grow the area. Measures: docs/simulator.md.\n",
      plan.episodes, plan.base.run().seed(), sim::ProfileName(base.profile), base.num_aircraft,
      base.area_m2 / 1e6, base.num_aircraft);
  if (!plan.tuned.empty()) {
    s += fmt::format("\n\"{}\" is the MVP tuned on a validation set for each count ({}):",
                     kTunedMvpLabel, plan.tuned_path);
    for (const TunedMvp& t : plan.tuned)
      s += fmt::format(" {} aircraft `{}`;", t.aircraft, t.policy);
    s += fmt::format(" density cells use the one for {} aircraft.\n", base.num_aircraft);
  }
  const std::vector<std::pair<const char*, const char*>> shown = {
      {"intrusions", "intrusions"},
      {"los_per_aircraft_hour", "LoS / aircraft-hour"},
      {"los_per_pair_hour", "LoS / pair-hour"},
      {"min_separation_frac", "min sep (x S)"},
      {"intrusion_free_share", "no-intrusion share"},
      {"extra_path_pct", "extra path %"},
      {"reward", "reward"}};
  for (const char* kind : {"aircraft", "density"}) {
    bool any = false;
    for (const auto& r : rows) any |= r.kind == kind;
    if (!any) continue;
    s += fmt::format("\n## {}\n\n| {} | area km^2 | policy |",
                     std::string(kind) == "aircraft" ? "Aircraft count at the base density"
                                                     : "Density at the base count",
                     std::string(kind) == "aircraft" ? "N" : "density (x base)");
    for (const auto& [key, label] : shown) s += fmt::format(" {} |", label);
    s += "\n|---|---|---|";
    for (size_t i = 0; i < shown.size(); ++i) s += "---|";
    s += "\n";
    for (const auto& r : rows) {
      if (r.kind != kind) continue;
      s += fmt::format(
          "| {} | {:.0f} | {} |",
          std::string(kind) == "aircraft" ? std::to_string(r.aircraft) : Num(r.density_rel),
          r.area_km2, r.policy);
      for (const auto& [key, label] : shown) {
        MeanInterval v;
        if (std::string_view(key) == "los_per_pair_hour") {
          v = PerPairHour(r);
        } else {
          for (size_t m = 0; m < Measures().size(); ++m) {
            if (std::string(Measures()[m].key) == key) v = r.measures[m];
          }
        }
        // Per pair-hour rates are small: 4 significant digits rather than 3 decimals.
        const bool small = std::string_view(key) == "los_per_pair_hour";
        const auto f = [&](double x) {
          return small ? fmt::format("{:.4g}", Clean(x)) : fmt::format("{:.3f}", Clean(x));
        };
        s += v.valid ? fmt::format(" {} [{}, {}] |", f(v.mean), f(v.low), f(v.high))
                     : fmt::format(" {} |", f(v.mean));
      }
      s += "\n";
    }
  }
  s += "\nFigures: `sweep_aircraft.png`";
  s += plan.density.empty() ? ".\n" : ", `sweep_density.png`.\n";
  return s;
}

}  // namespace skysep::evaluation
