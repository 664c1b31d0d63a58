// `skysep report`'s work, transport-free: run directories in, the paper's tables VI-VIII as
// Markdown and the curves behind figures 6-8 out (plotted by an embedded matplotlib script).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace skysep::cli {

// One run's per-episode series, in episode order.
struct RunSeries {
  std::string dir;
  std::string method;  // abs-fnn ... rel-transformer, or a reference policy (no-drift, random)
  uint64_t seed = 0;
  std::vector<double> reward, intrusions, drift_deg;
};

// Every run under `dirs`: a directory with episodes.csv is one run; otherwise its immediate
// subdirectories with episodes.csv are. The method comes from the run's config.txtpb
// (learner.architecture) or, for reference policies, from reference_policy.txt. Throws
// Error(kInvalidArgument) naming the directory when it holds no run or a file is malformed.
std::vector<RunSeries> LoadRuns(const std::vector<std::string>& dirs);

// One method's entry of a table: the best `window`-episode rolling average per seed (max for
// reward, min for intrusions and drift) and the 0-based episode where that window starts (the
// paper's convention).
struct TableEntry {
  std::string method;
  int seeds = 0;          // seeds with at least `window` episodes
  int episodes = 0;       // fewest episodes among its runs
  double value_mean = 0;  // mean over seeds of the best value
  double value_sd = 0;    // sample standard deviation over seeds (0 for one seed)
  double episode_mean = 0;
  double episode_sd = 0;
};
enum class Measure { kReward, kIntrusions, kDrift };
std::vector<TableEntry> Table(const std::vector<RunSeries>& runs, Measure measure, int window);

// Tables VI, VII and VIII as one Markdown document.
std::string MarkdownTables(const std::vector<RunSeries>& runs, int window);

// method,seed,episode,reward,intrusions,drift_deg: the input of the plotting script.
void WriteCurvesCsv(const std::vector<RunSeries>& runs, const std::string& path);

// Runs the built-in plotting script on `curves_csv`, writing fig6_reward.png,
// fig7_intrusions.png and fig8_drift.png into `out_dir`. Python is $SKYSEP_PYTHON, else
// /usr/bin/python3, else python3 on PATH; throws Error(kUnavailable) naming python3-matplotlib
// when it cannot plot.
void PlotFigures(const std::string& curves_csv, const std::string& out_dir, int window);

}  // namespace skysep::cli
