// `skysep report`'s work, transport-free: run directories in, the paper's tables VI-VIII as
// Markdown and the curves behind figures 6-8 out (plotted by an embedded matplotlib script).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace skysep::evaluation {

// One run's per-episode series, in episode order.
struct RunSeries {
  std::string dir;
  std::string method;  // abs-fnn ... rel-transformer, or a reference policy (no-drift, random)
  uint64_t seed = 0;
  std::vector<double> reward, intrusions, drift_deg;
  std::vector<int64_t> resumes;  // 0-based episodes where a resumed piece starts (wall_s drops)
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
  // 95 % t intervals over seeds of the mean best value and episode (the mean itself for 1 seed)
  double value_low = 0, value_high = 0;
  double episode_low = 0, episode_high = 0;
  // Seeds whose series gave a best episode (not constant); 0 shows the episode as "-".
  int episode_seeds = 0;
};
enum class Measure { kReward, kIntrusions, kDrift };
std::vector<TableEntry> Table(const std::vector<RunSeries>& runs, Measure measure, int window);

// Tables VI, VII and VIII as one Markdown document.
std::string MarkdownTables(const std::vector<RunSeries>& runs, int window);

// The held-out comparison of the experiment directories among `dirs` that have one
// (heldout/heldout.csv, written by `experiment`): per method, each measure's mean over its seeds'
// final policies with a 95 % t interval over seeds. Empty when no directory has one; throws
// Error(kInvalidArgument) naming the file when it is malformed.
std::string HeldoutMarkdown(const std::vector<std::string>& dirs);

// method,seed,episode,reward,intrusions,drift_deg,resumed: the input of the plotting script
// (resumed is 1 on the first episode of a resumed piece).
void WriteCurvesCsv(const std::vector<RunSeries>& runs, const std::string& path);

// Runs the built-in plotting script on `curves_csv`, writing fig6_reward.png,
// fig7_intrusions.png and fig8_drift.png into `out_dir`. Python is $SKYSEP_PYTHON, else
// /usr/bin/python3, else python3 on PATH; throws Error(kUnavailable) naming python3-matplotlib
// when it cannot plot.
void PlotFigures(const std::string& curves_csv, const std::string& out_dir, int window);

// Writes `script_text` to out_dir/.NAME.py, runs it with `args` on the python above and
// removes it; throws Error(kUnavailable) with python's output when it fails.
void RunPlotScript(const char* script_text, const std::string& name,
                   const std::vector<std::string>& args, const std::string& out_dir);

}  // namespace skysep::evaluation
