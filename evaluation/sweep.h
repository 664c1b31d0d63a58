// `skysep sweep`'s work: the same policies on scenario sets of varying traffic, as CSV,
// Markdown and plots.
#pragma once

#include <string>
#include <vector>

#include "evaluation/evaluation.h"
#include "evaluation/frontier.h"

namespace skysep::evaluation {

struct SweepPlan {
  pb::Config base;              // validated; its env sets the base count N0 and area A0
  std::vector<int> aircraft;    // N at the base density: area A0 N / N0
  std::vector<double> density;  // relative densities d at N0: area A0 / d
  int episodes = 100;
  bool deterministic = false;
  // When set (--tuned-mvp, tune-mvp's tuned.csv): every cell first evaluates "tuned MVP", the
  // MVP tuned for its aircraft count (density cells: the base count's).
  std::vector<TunedMvp> tuned;
  std::string tuned_path;
};

// One cell of the sweep for one policy.
struct SweepRow {
  std::string kind;  // "aircraft" or "density"
  int aircraft = 0;
  double density_rel = 1;
  double area_km2 = 0;
  std::string policy;
  int episodes = 0;
  std::vector<MeanInterval> measures;  // one per Measures(), t interval over scenarios
};

// Evaluates every cell (each on the base seed's scenarios for its N and area), then writes
// out_dir/sweep.csv, sweep.md and sweep_aircraft.png / sweep_density.png; returns the rows.
// With plan.tuned, a count it has no row for is refused before any cell runs.
std::vector<SweepRow> RunSweep(const std::vector<PolicySpec>& specs, const SweepPlan& plan,
                               const std::string& out_dir);

// The CSV and Markdown forms of `rows` (what RunSweep writes).
std::string SweepCsv(const std::vector<SweepRow>& rows);
std::string SweepMarkdown(const std::vector<SweepRow>& rows, const SweepPlan& plan);

}  // namespace skysep::evaluation
