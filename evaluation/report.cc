#include "evaluation/report.h"
#include "common/script.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "evaluation/report_plots_py.h"
#include "common/config.h"
#include "common/error.h"
#include "common/nets/architecture.h"
#include "common/sim/metrics.h"
#include "common/stats.h"

namespace skysep::evaluation {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string c;
  while (std::getline(ss, c, ',')) cells.push_back(c);
  return cells;
}

// Reads the reward, intrusions and drift_deg columns of an episodes.csv (by header name).
void ReadEpisodes(const fs::path& csv, RunSeries* run) {
  std::ifstream in(csv);
  std::string line;
  if (!std::getline(in, line))
    throw Error(ErrorCode::kInvalidArgument, csv.string() + ": empty file");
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
  const auto wall_it = std::find(header.begin(), header.end(), "wall_s");
  const bool has_wall = wall_it != header.end();
  const size_t cw = static_cast<size_t>(wall_it - header.begin());
  double last_wall = -1;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCsv(line);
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
    if (has_wall) {  // wall_s counts from the process start: it drops where a run resumed
      const double w = num(cw);
      if (w < last_wall) run->resumes.push_back(static_cast<int64_t>(run->reward.size()) - 1);
      last_wall = w;
    }
  }
}

// A trained run's method: its architecture, then what `experiment` names its variants by
// (-additive, -decay for an attention schedule, -k<K> for k nearest keys).
std::string MethodOf(const pb::LearnerConfig& l) {
  std::string m = nets::ArchitectureName(l.architecture());
  if (l.attention() == pb::LearnerConfig::ADDITIVE) m += "-additive";
  if (l.attention_lr_final_scale() != 1) m += "-decay";
  if (l.attention_k() > 0) m += "-k" + std::to_string(l.attention_k());
  return m;
}

RunSeries LoadRun(const fs::path& dir) {
  RunSeries r;
  r.dir = dir.string();
  const fs::path cfg = dir / "config.txtpb";
  if (!fs::exists(cfg))
    throw Error(ErrorCode::kInvalidArgument, dir.string() + ": no config.txtpb");
  const pb::Config c = LoadConfigFile(cfg.string());
  r.seed = c.run().seed();
  if (fs::exists(dir / "reference_policy.txt")) {
    std::ifstream in(dir / "reference_policy.txt");
    std::getline(in, r.method);
  } else {
    r.method = MethodOf(c.learner());
  }
  ReadEpisodes(dir / "episodes.csv", &r);
  return r;
}

// Known methods first in the paper's order, then the rest by name.
int Rank(const std::string& m) {
  static const std::vector<std::string> order = {"abs-fnn",
                                                 "rel-fnn",
                                                 "abs-transformer",
                                                 "rel-transformer",
                                                 "rel-transformer-additive",
                                                 "rel-transformer-decay",
                                                 "rel-gru",
                                                 "no-drift",
                                                 "random",
                                                 "mvp"};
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
    if (!fs::is_directory(p))
      throw Error(ErrorCode::kInvalidArgument, "'" + d + "' is not a directory");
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
    return std::make_tuple(Rank(a.method), a.method, a.seed) <
           std::make_tuple(Rank(b.method), b.method, b.seed);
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
      if (!b.constant) episodes.push_back(static_cast<double>(b.episode));
    }
    e.seeds = static_cast<int>(values.size());
    e.episode_seeds = static_cast<int>(episodes.size());
    if (e.seeds > 0) {
      std::tie(e.value_mean, e.value_sd) = MeanSd(values);
      const MeanInterval vi = TInterval(values);
      e.value_low = vi.low;
      e.value_high = vi.high;
    }
    if (e.episode_seeds > 0) {
      std::tie(e.episode_mean, e.episode_sd) = MeanSd(episodes);
      const MeanInterval ei = TInterval(episodes);
      e.episode_low = ei.low;
      e.episode_high = ei.high;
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
      {"Table VII: intrusions (time-steps in conflict per aircraft and episode)",
       Measure::kIntrusions, "lowest"},
      {"Table VIII: drift (degrees, mean over steps and aircraft)", Measure::kDrift, "lowest"}};
  std::string md;
  for (const Spec& s : specs) {
    const auto rows = Table(runs, s.m, window);
    bool several = false;
    for (const auto& r : rows) several = several || r.seeds > 1;
    md += fmt::format(
        "### {}\n\nThe {} {}-episode rolling average and the episode where its window "
        "starts (0-based: the published code's convention, its `moving_average` and "
        "the {} of its plotting script; the paper's text does not say){}; \"-\" when "
        "every window averages the same (no episode is best).\n\n",
        s.title, s.best, window, s.m == Measure::kReward ? "maximum" : "minimum",
        several ? "; with several seeds, the mean over seeds and its 95 % t interval "
                  "[low, high]"
                : "");
    md +=
        "| method | best rolling average | episode | seeds | episodes per run "
        "|\n|---|---|---|---|---|\n";
    for (const auto& r : rows) {
      if (r.seeds == 0) {
        md += fmt::format("| {} | n/a (fewer than {} episodes) | | 0 | {} |\n", r.method, window,
                          r.episodes);
      } else {
        const std::string value =
            r.seeds == 1
                ? fmt::format("{:.4f}", r.value_mean)
                : fmt::format("{:.4f} [{:.4f}, {:.4f}]", r.value_mean, r.value_low, r.value_high);
        const std::string episode = r.episode_seeds == 0 ? "-"
                                    : r.episode_seeds == 1
                                        ? fmt::format("{:.0f}", r.episode_mean)
                                        : fmt::format("{:.0f} [{:.0f}, {:.0f}]", r.episode_mean,
                                                      r.episode_low, r.episode_high);
        md += fmt::format("| {} | {} | {} | {} | {} |\n", r.method, value, episode, r.seeds,
                          r.episodes);
      }
    }
    md += "\n";
  }
  return md;
}

namespace {

// From heldout_scenarios.csv (when present): every policy after the first paired against it,
// scenario by scenario, on the primary measure (LoS events per aircraft-hour) and on
// intrusions, recomputed from the rows. Throws Error(kInvalidArgument) naming file and line for
// a malformed row.
std::string PairedFromScenarioRows(const fs::path& csv) {
  if (!fs::exists(csv)) return "";
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = SplitCsv(line);
  const auto column = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("{}: no column '{}'", csv.string(), name));
    }
    return static_cast<size_t>(it - header.begin());
  };
  const size_t c_scn = column("scenario"), c_pol = column("policy"),
               c_los = column("los_per_aircraft_hour"), c_int = column("intrusions");
  std::vector<std::string> order;
  std::map<std::string, std::map<int64_t, std::pair<double, double>>> rows;  // policy -> scenario
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCsv(line);
    const size_t need = std::max({c_scn, c_pol, c_los, c_int}) + 1;
    char* e1 = nullptr;
    char* e2 = nullptr;
    char* e3 = nullptr;
    const long long scn = cells.size() >= need ? std::strtoll(cells[c_scn].c_str(), &e1, 10) : -1;
    const double los = cells.size() >= need ? std::strtod(cells[c_los].c_str(), &e2) : NAN;
    const double intr = cells.size() >= need ? std::strtod(cells[c_int].c_str(), &e3) : NAN;
    if (cells.size() < need || *e1 != '\0' || *e2 != '\0' || *e3 != '\0' || scn < 0) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("{}:{}: malformed row", csv.string(), line_no));
    }
    if (!rows.count(cells[c_pol])) order.push_back(cells[c_pol]);
    rows[cells[c_pol]][scn] = {los, intr};
  }
  if (order.size() < 2) return "";
  const auto& base = rows[order[0]];
  std::string md = fmt::format(
      "Paired against `{}`, scenario by scenario, recomputed from `heldout_scenarios.csv` "
      "({} scenarios): mean difference and 95 % paired t interval.\n\n| policy | LoS / "
      "aircraft-hour (primary) | intrusions |\n|---|---|---|\n",
      order[0], base.size());
  for (size_t k = 1; k < order.size(); ++k) {
    std::vector<double> a_los, b_los, a_int, b_int;
    for (const auto& [scn, v] : rows[order[k]]) {
      const auto it = base.find(scn);
      if (it == base.end()) continue;
      a_los.push_back(v.first);
      b_los.push_back(it->second.first);
      a_int.push_back(v.second);
      b_int.push_back(it->second.second);
    }
    const MeanInterval l = PairedTInterval(a_los, b_los), i = PairedTInterval(a_int, b_int);
    md += fmt::format("| {} | {:+.3f} [{:+.3f}, {:+.3f}] | {:+.3f} [{:+.3f}, {:+.3f}] |\n",
                      order[k], l.mean, l.low, l.high, i.mean, i.low, i.high);
  }
  return md + "\n";
}

}  // namespace

std::string HeldoutMarkdown(const std::vector<std::string>& dirs) {
  static const std::vector<std::pair<std::string, std::string>> kShown = {
      {"reward", "reward"},
      {"intrusions", "intrusions"},
      {"drift_deg", "drift (deg)"},
      {"los_per_aircraft_hour", "LoS / aircraft-hour"},
      {"min_separation_frac", "min sep (x S)"},
      {"intrusion_free_share", "no-intrusion share"},
      {"extra_path_pct", "extra path %"}};
  std::string md;
  for (const std::string& d : dirs) {
    const fs::path csv = fs::path(d) / "heldout" / "heldout.csv";
    if (!fs::exists(csv)) continue;
    // method -> measure -> one mean per seed (policies in file order)
    std::vector<std::string> order;
    std::map<std::string, std::map<std::string, std::vector<double>>> values;
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    if (line.rfind("policy,measure,mean", 0) != 0) {
      throw Error(ErrorCode::kInvalidArgument,
                  csv.string() + ": not a held-out table (header '" + line + "')");
    }
    int line_no = 1;
    while (std::getline(in, line)) {
      ++line_no;
      if (line.empty()) continue;
      const std::vector<std::string> cells = SplitCsv(line);
      char* end = nullptr;
      const double v = cells.size() >= 3 ? std::strtod(cells[2].c_str(), &end) : NAN;
      if (cells.size() < 3 || end == cells[2].c_str()) {
        throw Error(ErrorCode::kInvalidArgument,
                    fmt::format("{}:{}: malformed row", csv.string(), line_no));
      }
      std::string method = cells[0];
      const size_t s = method.rfind("-s");
      if (s != std::string::npos && s + 2 < method.size() &&
          method.find_first_not_of("0123456789", s + 2) == std::string::npos) {
        method = method.substr(0, s);
      }
      if (!values.count(method)) order.push_back(method);
      values[method][cells[1]].push_back(v);
    }
    md += fmt::format(
        "### Held-out comparison: `{}`\n\nEach run's final checkpoint, acting "
        "deterministically, and the reference policies on one scenario set no run "
        "trained on (`heldout/heldout.md` names it and gives every policy's paired "
        "differences against the first, with 95 % intervals over scenarios). Here: "
        "per method, the mean over its seeds; with several seeds, the 95 % t "
        "interval over seeds in brackets.\n\n| policy | runs |",
        d);
    for (const auto& [key, label] : kShown) md += " " + label + " |";
    md += "\n|---|---|";
    for (size_t i = 0; i < kShown.size(); ++i) md += "---|";
    md += "\n";
    for (const auto& m : order) {
      const auto& per = values[m];
      const size_t seeds = per.count("reward") ? per.at("reward").size() : 0;
      md += fmt::format("| {} | {} |", m, seeds);  // references: one run
      for (const auto& [key, label] : kShown) {
        if (!per.count(key)) {
          md += " n/a |";
          continue;
        }
        const MeanInterval t = TInterval(per.at(key));
        const auto clean = [](double v) { return std::abs(v) < 5e-4 ? 0.0 : v; };  // no -0.000
        md += t.valid ? fmt::format(" {:.3f} [{:.3f}, {:.3f}] |", clean(t.mean), clean(t.low),
                                    clean(t.high))
                      : fmt::format(" {:.3f} |", clean(t.mean));
      }
      md += "\n";
    }
    md += "\n";
    md += PairedFromScenarioRows(fs::path(d) / "heldout" / "heldout_scenarios.csv");
  }
  return md;
}

void WriteCurvesCsv(const std::vector<RunSeries>& runs, const std::string& path) {
  std::ofstream out(path, std::ios::trunc);
  out << "method,seed,episode,reward,intrusions,drift_deg,resumed\n";
  for (const auto& r : runs) {
    for (size_t i = 0; i < r.reward.size(); ++i) {
      const bool resumed =
          std::find(r.resumes.begin(), r.resumes.end(), static_cast<int64_t>(i)) != r.resumes.end();
      out << fmt::format("{},{},{},{:.6g},{:.6g},{:.6g},{}\n", r.method, r.seed, i + 1, r.reward[i],
                         r.intrusions[i], r.drift_deg[i], resumed ? 1 : 0);
    }
  }
  out.flush();
  if (!out) throw Error(ErrorCode::kIo, "cannot write '" + path + "'");
}

void RunPlotScript(const char* script_text, const std::string& name,
                   const std::vector<std::string>& args, const std::string& out_dir) {
  std::string python = "python3";
  if (const char* p = std::getenv("SKYSEP_PYTHON")) {
    python = p;
  } else if (fs::exists("/usr/bin/python3")) {
    python = "/usr/bin/python3";
  }
  const ScriptResult r = RunScript(python, script_text, out_dir + "/." + name + ".py", args);
  if (r.status != 0) {
    throw Error(ErrorCode::kUnavailable,
                fmt::format("plotting with {} failed (it needs matplotlib: apt-get install "
                            "python3-matplotlib; set SKYSEP_PYTHON to use another python):\n{}",
                            python, r.output));
  }
}

void PlotFigures(const std::string& curves_csv, const std::string& out_dir, int window) {
  RunPlotScript(kReportPlotsPy, "plot_report", {curves_csv, out_dir, std::to_string(window)},
                out_dir);
}

}  // namespace skysep::evaluation
