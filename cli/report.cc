#include "cli/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "cli/report_plots_py.h"
#include "common/config.h"
#include "common/error.h"
#include "common/nets/networks.h"
#include "common/sim/metrics.h"

namespace skysep::cli {
namespace {

namespace fs = std::filesystem;

// Reads the reward, intrusions and drift_deg columns of an episodes.csv (by header name).
void ReadEpisodes(const fs::path& csv, RunSeries* run) {
  std::ifstream in(csv);
  std::string line;
  if (!std::getline(in, line)) throw Error(ErrorCode::kInvalidArgument, csv.string() + ": empty file");
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string h;
    while (std::getline(ss, h, ',')) header.push_back(h);
  }
  const auto col = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) {
      throw Error(ErrorCode::kInvalidArgument, csv.string() + ": no column '" + name + "'");
    }
    return static_cast<size_t>(it - header.begin());
  };
  const size_t cr = col("reward"), ci = col("intrusions"), cd = col("drift_deg");
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    const auto num = [&](size_t k) {
      char* end = nullptr;
      const double v = k < cells.size() ? std::strtod(cells[k].c_str(), &end) : NAN;
      if (k >= cells.size() || end == cells[k].c_str() || !std::isfinite(v)) {
        throw Error(ErrorCode::kInvalidArgument,
                    fmt::format("{}:{}: column '{}' is not a finite number", csv.string(), line_no,
                                header[k]));
      }
      return v;
    };
    run->reward.push_back(num(cr));
    run->intrusions.push_back(num(ci));
    run->drift_deg.push_back(num(cd));
  }
}

RunSeries LoadRun(const fs::path& dir) {
  RunSeries r;
  r.dir = dir.string();
  const fs::path cfg = dir / "config.txtpb";
  if (!fs::exists(cfg)) throw Error(ErrorCode::kInvalidArgument, dir.string() + ": no config.txtpb");
  const pb::Config c = LoadConfigFile(cfg.string());
  r.seed = c.run().seed();
  if (fs::exists(dir / "reference_policy.txt")) {
    std::ifstream in(dir / "reference_policy.txt");
    std::getline(in, r.method);
  } else {
    r.method = nets::ArchitectureName(c.learner().architecture());
  }
  ReadEpisodes(dir / "episodes.csv", &r);
  return r;
}

// Known methods first in the paper's order, then the rest by name.
int Rank(const std::string& m) {
  static const std::vector<std::string> order = {"abs-fnn", "rel-fnn", "abs-transformer",
                                                 "rel-transformer", "no-drift", "random"};
  const auto it = std::find(order.begin(), order.end(), m);
  return it == order.end() ? static_cast<int>(order.size()) : static_cast<int>(it - order.begin());
}

std::pair<double, double> MeanSd(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x / static_cast<double>(v.size());
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return {m, v.size() > 1 ? std::sqrt(s / static_cast<double>(v.size() - 1)) : 0.0};
}

}  // namespace

std::vector<RunSeries> LoadRuns(const std::vector<std::string>& dirs) {
  std::vector<RunSeries> runs;
  for (const std::string& d : dirs) {
    const fs::path p(d);
    if (!fs::is_directory(p)) throw Error(ErrorCode::kInvalidArgument, "'" + d + "' is not a directory");
    if (fs::exists(p / "episodes.csv")) {
      runs.push_back(LoadRun(p));
      continue;
    }
    std::vector<fs::path> subs;
    for (const auto& e : fs::directory_iterator(p)) {
      if (e.is_directory() && fs::exists(e.path() / "episodes.csv")) subs.push_back(e.path());
    }
    if (subs.empty()) {
      throw Error(ErrorCode::kInvalidArgument,
                  "'" + d + "' holds no run (no episodes.csv in it or in its subdirectories)");
    }
    std::sort(subs.begin(), subs.end());
    for (const auto& s : subs) runs.push_back(LoadRun(s));
  }
  std::stable_sort(runs.begin(), runs.end(), [](const RunSeries& a, const RunSeries& b) {
    return std::make_tuple(Rank(a.method), a.method, a.seed) < std::make_tuple(Rank(b.method), b.method, b.seed);
  });
  return runs;
}

std::vector<TableEntry> Table(const std::vector<RunSeries>& runs, Measure measure, int window) {
  std::map<std::string, std::vector<const RunSeries*>> by_method;
  std::vector<std::string> order;
  for (const auto& r : runs) {
    if (!by_method.count(r.method)) order.push_back(r.method);
    by_method[r.method].push_back(&r);
  }
  std::vector<TableEntry> out;
  for (const auto& m : order) {
    TableEntry e;
    e.method = m;
    e.episodes = INT32_MAX;
    std::vector<double> values, episodes;
    for (const RunSeries* r : by_method[m]) {
      const std::vector<double>& s = measure == Measure::kReward       ? r->reward
                                     : measure == Measure::kIntrusions ? r->intrusions
                                                                       : r->drift_deg;
      e.episodes = std::min(e.episodes, static_cast<int>(s.size()));
      const sim::RollingBest b = sim::BestRollingMean(s, window, measure == Measure::kReward);
      if (!b.valid) continue;
      values.push_back(b.value);
      episodes.push_back(static_cast<double>(b.episode));
    }
    e.seeds = static_cast<int>(values.size());
    if (e.seeds > 0) {
      std::tie(e.value_mean, e.value_sd) = MeanSd(values);
      std::tie(e.episode_mean, e.episode_sd) = MeanSd(episodes);
    }
    out.push_back(e);
  }
  return out;
}

std::string MarkdownTables(const std::vector<RunSeries>& runs, int window) {
  struct Spec {
    const char* title;
    Measure m;
    const char* best;
  };
  const Spec specs[] = {
      {"Table VI: reward", Measure::kReward, "highest"},
      {"Table VII: intrusions (time-steps in conflict per aircraft and episode)", Measure::kIntrusions, "lowest"},
      {"Table VIII: drift (degrees, mean over steps and aircraft)", Measure::kDrift, "lowest"}};
  std::string md;
  for (const Spec& s : specs) {
    const auto rows = Table(runs, s.m, window);
    bool several = false;
    for (const auto& r : rows) several = several || r.seeds > 1;
    md += fmt::format("### {}\n\nThe {} {}-episode rolling average and the episode where its window "
                      "starts (0-based, the paper's convention){}.\n\n",
                      s.title, s.best, window, several ? "; mean ± standard deviation over seeds" : "");
    md += "| method | best rolling average | episode | seeds | episodes per run |\n|---|---|---|---|---|\n";
    for (const auto& r : rows) {
      if (r.seeds == 0) {
        md += fmt::format("| {} | n/a (fewer than {} episodes) | | 0 | {} |\n", r.method, window, r.episodes);
      } else if (r.seeds == 1) {
        md += fmt::format("| {} | {:.4f} | {:.0f} | 1 | {} |\n", r.method, r.value_mean, r.episode_mean, r.episodes);
      } else {
        md += fmt::format("| {} | {:.4f} ± {:.4f} | {:.0f} ± {:.0f} | {} | {} |\n", r.method,
                          r.value_mean, r.value_sd, r.episode_mean, r.episode_sd, r.seeds, r.episodes);
      }
    }
    md += "\n";
  }
  return md;
}

void WriteCurvesCsv(const std::vector<RunSeries>& runs, const std::string& path) {
  std::ofstream out(path, std::ios::trunc);
  out << "method,seed,episode,reward,intrusions,drift_deg\n";
  for (const auto& r : runs) {
    for (size_t i = 0; i < r.reward.size(); ++i) {
      out << fmt::format("{},{},{},{:.6g},{:.6g},{:.6g}\n", r.method, r.seed, i + 1, r.reward[i],
                         r.intrusions[i], r.drift_deg[i]);
    }
  }
  out.flush();
  if (!out) throw Error(ErrorCode::kIo, "cannot write '" + path + "'");
}

void PlotFigures(const std::string& curves_csv, const std::string& out_dir, int window) {
  std::string python = "python3";
  if (const char* p = std::getenv("SKYSEP_PYTHON")) {
    python = p;
  } else if (fs::exists("/usr/bin/python3")) {
    python = "/usr/bin/python3";
  }
  const std::string script = out_dir + "/.plot_report.py";
  {
    std::ofstream s(script, std::ios::trunc);
    s << kReportPlotsPy;
    if (!s) throw Error(ErrorCode::kIo, "cannot write '" + script + "'");
  }
  const std::string cmd = fmt::format("'{}' '{}' '{}' '{}' {} 2>&1", python, script, curves_csv,
                                      out_dir, window);
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) throw Error(ErrorCode::kUnavailable, "cannot start " + python);
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
  const int status = pclose(pipe);
  fs::remove(script);
  if (status != 0) {
    throw Error(ErrorCode::kUnavailable,
                fmt::format("plotting with {} failed (it needs matplotlib: apt-get install "
                            "python3-matplotlib; set SKYSEP_PYTHON to use another python):\n{}",
                            python, out));
  }
}

}  // namespace skysep::cli
