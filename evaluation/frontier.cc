#include "evaluation/frontier.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/sim/reference_policies.h"
#include "common/stats.h"
#include "evaluation/frontier_plots_py.h"
#include "evaluation/report.h"

namespace skysep::evaluation {

sim::EnvParams ParamsAtCount(const pb::Config& base, int n) {
  const sim::EnvParams b = sim::ResolveEnvParams(base.env());
  pb::EnvConfig env = base.env();
  env.set_num_aircraft(n);
  env.clear_num_aircraft_min();
  env.clear_num_aircraft_max();
  env.set_airspace_area_m2(b.area_m2 * n / b.num_aircraft);
  return sim::ResolveEnvParams(env);
}

std::vector<std::string> MvpGridNames(const std::vector<double>& lookahead,
                                      const std::vector<double>& margin) {
  std::vector<std::string> names;
  for (const double l : lookahead) {
    for (const double m : margin) names.push_back(fmt::format("mvp:{:g}:{:g}", l, m));
  }
  return names;
}

namespace {

std::vector<double> Of(const PolicyRun& r, double (*f)(const sim::EpisodeMetrics&)) {
  std::vector<double> v;
  for (const sim::EpisodeMetrics& e : r.episodes) v.push_back(f(e));
  return v;
}
double Los(const sim::EpisodeMetrics& e) { return e.safety.los_per_aircraft_hour(); }
double Path(const sim::EpisodeMetrics& e) { return e.safety.extra_path_pct(); }
double Sep(const sim::EpisodeMetrics& e) { return e.safety.min_separation_frac(); }

// q has no more LoS and no more extra path than p (means), and less of one.
bool Dominates(const FrontierPoint& q, const FrontierPoint& p) {
  return q.los.mean <= p.los.mean && q.extra_path.mean <= p.extra_path.mean &&
         (q.los.mean < p.los.mean || q.extra_path.mean < p.extra_path.mean);
}
bool IsMvp(const FrontierPoint& p) { return p.kind == "grid" || p.kind == "tuned"; }

}  // namespace

void JudgeFrontier(std::vector<FrontierPoint>* points) {
  SKYSEP_CHECK(!points->empty() && (*points)[0].kind == "tuned",
               "JudgeFrontier: the tuned MVP comes first");
  const FrontierPoint& tuned = (*points)[0];
  for (FrontierPoint& p : *points) {
    if (IsMvp(p)) continue;
    const FrontierPoint* by = nullptr;
    for (const FrontierPoint& g : *points) {
      if (IsMvp(g) && Dominates(g, p) && (by == nullptr || g.los.mean < by->los.mean)) by = &g;
    }
    const bool no_worse =
        p.los.mean <= tuned.los.mean && p.extra_path.mean <= tuned.extra_path.mean;
    const bool better = p.los.mean < tuned.los.mean || p.extra_path.mean < tuned.extra_path.mean;
    if (by != nullptr) {
      p.verdict = "dominated by " + by->label;
    } else if (no_worse && better) {
      // Significance: each paired interval at or below zero, one strictly below.
      const bool sure = p.los_vs_tuned.high <= 0 && p.path_vs_tuned.high <= 0 &&
                        (p.los_vs_tuned.high < 0 || p.path_vs_tuned.high < 0);
      p.verdict = sure ? "dominates the tuned MVP (paired intervals at or below 0)"
                       : "dominates the tuned MVP by means (a paired interval reaches above 0)";
    } else if (no_worse) {
      p.verdict = "matches the tuned MVP";
    } else {
      p.verdict = "trades";
    }
  }
}

std::vector<FrontierLevel> RunFrontier(const std::vector<PolicySpec>& specs,
                                       const FrontierPlan& plan) {
  auto logger = log::Get("frontier");
  if (plan.aircraft.empty()) throw Error(ErrorCode::kInvalidArgument, "--aircraft: name a count");
  if (plan.episodes.size() != 1 && plan.episodes.size() != plan.aircraft.size()) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("--episodes: {} values for {} aircraft counts (give one, or one per "
                            "count)",
                            plan.episodes.size(), plan.aircraft.size()));
  }
  for (const int n : plan.aircraft) {  // all, before any work
    RefuseValidationScenarios(TunedFor(plan.tuned, n, plan.tuned_path), plan.seed, plan.tuned_path);
  }
  const std::vector<std::string> grid = MvpGridNames(plan.lookahead, plan.margin);
  std::vector<FrontierLevel> levels;
  for (size_t c = 0; c < plan.aircraft.size(); ++c) {
    const int n = plan.aircraft[c];
    FrontierLevel level;
    level.aircraft = n;
    level.tuned = TunedFor(plan.tuned, n, plan.tuned_path).policy;
    level.set.params = ParamsAtCount(plan.base, n);
    level.set.params.nmac_radius_m = plan.nmac_radius_m;
    level.set.seed = plan.seed;
    level.set.episodes = plan.episodes.size() == 1 ? plan.episodes[0] : plan.episodes[c];
    std::vector<PolicySpec> all;
    std::vector<std::string> kinds;
    const auto add = [&](PolicySpec s, const std::string& kind) {
      all.push_back(std::move(s));
      kinds.push_back(kind);
    };
    PolicySpec tuned = ParsePolicy(level.tuned);
    tuned.display = "tuned " + level.tuned;
    add(tuned, "tuned");
    if (level.tuned != "mvp") add(ParsePolicy("mvp"), "authors");
    for (const std::string& g : grid) {
      if (g != level.tuned) add(ParsePolicy(g), "grid");
    }
    for (const PolicySpec& s : specs) add(s, "policy");
    logger->info("{} aircraft ({}/{}): {} policies on {}", n, c + 1, plan.aircraft.size(),
                 all.size(), level.set.Describe());
    level.runs = EvaluatePolicies(all, level.set, plan.deterministic, "frontier");
    for (size_t k = 0; k < level.runs.size(); ++k) {
      const PolicyRun& r = level.runs[k];
      FrontierPoint p;
      p.label = r.label;
      p.kind = kinds[k];
      p.los = TInterval(Of(r, Los));
      p.extra_path = TInterval(Of(r, Path));
      p.los_vs_tuned = PairedTInterval(Of(r, Los), Of(level.runs[0], Los));
      p.path_vs_tuned = PairedTInterval(Of(r, Path), Of(level.runs[0], Path));
      p.min_sep_p1 = Quantile(Of(r, Sep), 0.01);
      int64_t nmac = 0;
      double hours = 0;
      for (const sim::EpisodeMetrics& e : r.episodes) {
        nmac += e.safety.nmac_events;
        hours += e.safety.aircraft_hours;
      }
      p.nmac_per_aircraft_hour = hours > 0 ? nmac / hours : 0;
      level.points.push_back(p);
    }
    JudgeFrontier(&level.points);
    levels.push_back(std::move(level));
  }
  return levels;
}

namespace {
std::string Interval(const MeanInterval& m, const char* f) {
  return fmt::format(fmt::runtime(std::string(f) + " [" + f + ", " + f + "]"), m.mean, m.low,
                     m.high);
}
}  // namespace

std::string FrontierMarkdown(const std::vector<FrontierLevel>& levels) {
  std::string md;
  for (const FrontierLevel& l : levels) {
    md += fmt::format(
        "## {} aircraft\n\n{}; the MVP tuned for this count on the validation set: "
        "`{}`.\n\n",
        l.aircraft, l.set.Describe(), l.tuned);
    md +=
        "| policy | LoS / ac-hour | extra path % | LoS vs tuned MVP (paired) | extra path vs "
        "tuned MVP (paired) | min sep p1 (x S) | NMAC / ac-hour | verdict |\n"
        "|---|---|---|---|---|---|---|---|\n";
    for (const FrontierPoint& p : l.points) {
      if (p.kind == "grid") continue;
      md +=
          fmt::format("| {} | {} | {} | {} | {} | {:.3f} | {:.4f} | {} |\n", p.label,
                      Interval(p.los, "{:.3f}"), Interval(p.extra_path, "{:.2f}"),
                      p.kind == "tuned" ? "-" : Interval(p.los_vs_tuned, "{:+.3f}"),
                      p.kind == "tuned" ? "-" : Interval(p.path_vs_tuned, "{:+.2f}"), p.min_sep_p1,
                      p.nmac_per_aircraft_hour, p.verdict.empty() ? "-" : p.verdict);
    }
    // The grid's non-dominated points, by LoS: the curve of the figure.
    std::vector<const FrontierPoint*> front;
    for (const FrontierPoint& p : l.points) {
      if (!IsMvp(p)) continue;
      bool dominated = false;
      for (const FrontierPoint& q : l.points) dominated |= IsMvp(q) && Dominates(q, p);
      if (!dominated) front.push_back(&p);
    }
    std::sort(front.begin(), front.end(), [](const FrontierPoint* a, const FrontierPoint* b) {
      return a->los.mean < b->los.mean;
    });
    md += "\nMVP's frontier over the grid (no setting has both fewer LoS and less extra path): ";
    for (size_t k = 0; k < front.size(); ++k) {
      md += fmt::format("{}`{}` ({:.3f}, {:.2f} %)", k ? ", " : "", front[k]->label,
                        front[k]->los.mean, front[k]->extra_path.mean);
    }
    md += "\n\n";
    for (const PolicyRun& run : l.runs) {
      if (run.override_share >= 0) {
        md += fmt::format("{}: the shield overrode {:.2f} % of aircraft-steps.\n\n", run.label,
                          100 * run.override_share);
      }
    }
  }
  return md;
}

std::string FrontierCsv(const std::vector<FrontierLevel>& levels) {
  std::string csv =
      "aircraft,policy,kind,los,los_low,los_high,extra_path,extra_path_low,extra_path_high,"
      "los_vs_tuned,los_vs_tuned_low,los_vs_tuned_high,path_vs_tuned,path_vs_tuned_low,"
      "path_vs_tuned_high,min_separation_p1,nmac_per_aircraft_hour,verdict\n";
  for (const FrontierLevel& l : levels) {
    for (const FrontierPoint& p : l.points) {
      csv += fmt::format(
          "{},{},{},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},"
          "{:.8g},{:.8g},{:.8g},{:.8g},{}\n",
          l.aircraft, p.label, p.kind, p.los.mean, p.los.low, p.los.high, p.extra_path.mean,
          p.extra_path.low, p.extra_path.high, p.los_vs_tuned.mean, p.los_vs_tuned.low,
          p.los_vs_tuned.high, p.path_vs_tuned.mean, p.path_vs_tuned.low, p.path_vs_tuned.high,
          p.min_sep_p1, p.nmac_per_aircraft_hour, p.verdict);
    }
  }
  return csv;
}

std::string FrontierRowsCsv(const std::vector<FrontierLevel>& levels) {
  std::string csv =
      "aircraft,scenario,policy,los_events,aircraft_hours,los_per_aircraft_hour,"
      "min_separation_frac,nmac_events,extra_path_pct\n";
  for (const FrontierLevel& l : levels) {
    for (const PolicyRun& r : l.runs) {
      for (size_t e = 0; e < r.episodes.size(); ++e) {
        const sim::SafetyMetrics& m = r.episodes[e].safety;
        csv += fmt::format("{},{},{},{},{:.17g},{:.17g},{:.17g},{},{:.17g}\n", l.aircraft, e,
                           r.label, m.los_events, m.aircraft_hours, m.los_per_aircraft_hour(),
                           m.min_separation_frac(), m.nmac_events, m.extra_path_pct());
      }
    }
  }
  return csv;
}

void PlotFrontier(const std::string& out_dir) {
  RunPlotScript(kFrontierPlotsPy, "plot_frontier", {out_dir + "/frontier.csv", out_dir}, out_dir);
}

}  // namespace skysep::evaluation
