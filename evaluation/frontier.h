// The strongest baseline at each traffic level and the safety-efficiency frontier: MVP tuned on
// a validation set per aircraft count (`tune-mvp --aircraft 20,100,1000`, tuned.csv), and per
// count every policy placed against MVP's whole grid of look-ahead and margin (`skysep
// frontier`): LoS events per aircraft-hour against extra path.
#pragma once

#include <string>
#include <vector>

#include "evaluation/evaluation.h"
#include "evaluation/tuned_mvp.h"

namespace skysep::evaluation {

// The env of `base` with exactly `n` aircraft at its density (area A0 n / N0), as sweep's
// aircraft cells.
sim::EnvParams ParamsAtCount(const pb::Config& base, int n);

// MVP's candidates: "mvp:L:M" for every look-ahead L and margin M.
std::vector<std::string> MvpGridNames(const std::vector<double>& lookahead,
                                      const std::vector<double>& margin);

// One policy at one traffic level.
struct FrontierPoint {
  std::string label;
  std::string kind;              // "tuned" (the validation's choice), "authors", "grid", "policy"
  MeanInterval los, extra_path;  // t intervals over scenarios
  MeanInterval los_vs_tuned, path_vs_tuned;  // paired against the tuned MVP
  double min_sep_p1 = 0;
  double nmac_per_aircraft_hour = 0;
  std::string verdict;  // JudgeFrontier's
};

// Each point of kind "authors" or "policy" judged by means against the MVP points ("grid" and
// the tuned one, which comes first): "dominated by mvp:L:M" when an MVP setting has no more LoS
// and no more extra path, and less of one (the one with the fewest LoS named); else "dominates
// the tuned MVP" when it has no more of either than the tuned MVP and less of one, saying
// whether both paired intervals lie at or below zero; "matches the tuned MVP" when equal;
// else "trades" (better on one, worse on the other).
void JudgeFrontier(std::vector<FrontierPoint>* points);

struct FrontierLevel {
  int aircraft = 0;
  ScenarioSet set;
  std::string tuned;  // the tuned MVP's name
  std::vector<FrontierPoint> points;
  std::vector<PolicyRun> runs;  // in points' order
};

struct FrontierPlan {
  pb::Config base;
  std::vector<int> aircraft;
  std::vector<TunedMvp> tuned;
  std::string tuned_path;
  std::vector<double> lookahead = {120, 300, 600, 1800, 3600};
  std::vector<double> margin = {1.0, 1.1, 1.2, 1.5};
  std::vector<int> episodes;  // one per count, or one for all
  uint64_t seed = 1000;
  double nmac_radius_m = 150;
  bool deterministic = true;
};

// Per count: the tuned MVP first, the authors' MVP, the grid, then `specs`, on the same
// scenarios. Throws what EvaluatePolicies throws, and Error(kInvalidArgument) for a count
// without a tuned MVP.
std::vector<FrontierLevel> RunFrontier(const std::vector<PolicySpec>& specs,
                                       const FrontierPlan& plan);

// frontier.md's body, frontier.csv (aircraft,policy,kind,los,los_low,los_high,extra_path,
// extra_path_low,extra_path_high,los_vs_tuned,los_vs_tuned_low,los_vs_tuned_high,
// path_vs_tuned,path_vs_tuned_low,path_vs_tuned_high,min_separation_p1,
// nmac_per_aircraft_hour,verdict) and the per-scenario rows (aircraft,scenario,policy,
// los_events,aircraft_hours,los_per_aircraft_hour,min_separation_frac,nmac_events,
// extra_path_pct).
std::string FrontierMarkdown(const std::vector<FrontierLevel>& levels);
std::string FrontierCsv(const std::vector<FrontierLevel>& levels);
std::string FrontierRowsCsv(const std::vector<FrontierLevel>& levels);
// out_dir/frontier_N<n>.png per count from out_dir/frontier.csv.
void PlotFrontier(const std::string& out_dir);

}  // namespace skysep::evaluation
