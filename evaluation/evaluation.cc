#include "evaluation/evaluation.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string_view>

#include "actor/evaluate.h"
#include "common/seeds.h"
#include "common/error.h"
#include "common/json.h"
#include "common/log.h"
#include "common/sim/env.h"

namespace skysep::evaluation {
namespace {

using Clock = std::chrono::steady_clock;

// Rounding noise (an extra path of -1e-13 %) prints as 0, not -0.0000.
double Clean(double v) { return std::abs(v) < 5e-5 ? 0.0 : v; }

std::string Signed(double v) { return std::isfinite(v) ? fmt::format("{:+.4f}", Clean(v)) : "n/a"; }

std::string Fixed(double v) { return std::isfinite(v) ? fmt::format("{:.4f}", Clean(v)) : "n/a"; }

std::string BestJson(const sim::RollingBest& b) { return b.valid ? JsonNumber(b.value) : "null"; }

std::string FormatBest(const sim::RollingBest& b) {
  if (!b.valid) return fmt::format("{:>18}", "n/a");
  return fmt::format("{:10.4f} ({:>5})", b.value,
                     b.constant ? std::string("-") : std::to_string(b.episode));
}

// Every measure of one policy as JSON members (no braces).
std::string PolicyMembers(const ScenarioSet& set, const PolicyRun& r) {
  const sim::EnvParams& p = set.params;
  std::string s = fmt::format(
      "\"policy\": {}, \"profile\": \"{}\", \"aircraft\": {}, \"seed\": {}, \"episodes\": {}",
      JsonString(r.label), sim::ProfileName(p.profile), p.num_aircraft, set.seed,
      r.episodes.size());
  for (const EvalMeasure& m : Measures()) {
    const std::vector<double> v = Values(r, m);
    const sim::SeriesSummary sum = sim::Summarize(v, 100, /*maximize=*/false);
    s += fmt::format(", \"{}\": {}, \"{}_sem\": {}", m.key, JsonNumber(sum.mean), m.key,
                     JsonNumber(sum.sem));
  }
  std::vector<double> reward, intrusions, drift, min_sep;
  for (const auto& e : r.episodes) {
    reward.push_back(e.reward);
    intrusions.push_back(e.intrusions);
    drift.push_back(e.drift_deg);
    min_sep.push_back(e.safety.min_separation_m);
  }
  s +=
      fmt::format(", \"reward_best100\": {}, \"intrusions_best100\": {}, \"drift_deg_best100\": {}",
                  BestJson(sim::BestRollingMean(reward, 100, true)),
                  BestJson(sim::BestRollingMean(intrusions, 100, false)),
                  BestJson(sim::BestRollingMean(drift, 100, false)));
  const double p5 = Quantile(min_sep, 0.05), median = Quantile(min_sep, 0.5);
  s += fmt::format(
      ", \"min_separation_p5_m\": {}, \"min_separation_median_m\": {}, "
      "\"min_separation_p5_frac\": {}, \"min_separation_median_frac\": {}, "
      "\"agent_steps_per_s\": {:.1f}",
      JsonNumber(p5), JsonNumber(median), JsonNumber(p5 / p.separation_m),
      JsonNumber(median / p.separation_m), r.agent_steps_per_s);
  if (r.override_share >= 0) {
    s += fmt::format(", \"shield_override_share\": {}", JsonNumber(r.override_share));
  }
  return s;
}

}  // namespace

std::string JsonNumber(double v) { return std::isfinite(v) ? fmt::format("{:.10g}", v) : "null"; }

std::string ScenarioSet::Describe() const {
  const int lo = params.min_aircraft(), hi = params.num_aircraft;
  const double mean = 0.5 * (lo + hi);
  if (!scenes.empty()) {
    return fmt::format("{} {} scenarios from {}, {} profile, {} aircraft", scenes.size(), origin,
                       source, sim::ProfileName(params.profile),
                       lo == hi ? std::to_string(hi) : fmt::format("{} to {}", lo, hi));
  }
  return fmt::format(
      "seed {}, {} scenarios, {} profile, {} aircraft, {:.0f} km^2 airspaces "
      "({}{:.2f} aircraft per 10,000 km^2)",
      seed, episodes, sim::ProfileName(params.profile),
      lo == hi ? std::to_string(hi) : fmt::format("{} to {} (uniform per scenario)", lo, hi),
      params.area_m2 / 1e6, lo == hi ? "" : "mean ", mean / (params.area_m2 / 1e10));
}

std::vector<PolicyRun> EvaluatePolicies(const std::vector<PolicySpec>& specs,
                                        const ScenarioSet& set, bool deterministic,
                                        const std::string& logger_name, const PolicyWrap& wrap) {
  RefuseTrainingScenarios(specs, set);
  auto logger = log::Get(logger_name);
  std::vector<PolicyRun> runs;
  for (size_t k = 0; k < specs.size(); ++k) {
    // Every policy draws from the same policy stream, so a policy listed twice scores twice
    // the same; scenarios come from the env stream alone.
    auto built = BuildPolicy(specs[k], set.params, seeds::EvalPolicy(set.seed), deterministic);
    std::unique_ptr<sim::Policy> wrapped = wrap ? wrap(built->policy()) : nullptr;
    sim::Policy* policy = wrapped ? wrapped.get() : built->policy();
    PolicyRun run;
    run.label = PolicyLabel(specs[k], deterministic);
    const auto started = Clock::now();
    const auto progress = [&](int done, int total, double rate) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - started).count();
      logger->info("{}{}: episode {}/{} ({:.0f}%), {:.0f} agent-steps/s, ETA {:.0f} s",
                   specs.size() > 1 ? fmt::format("policy {}/{} ", k + 1, specs.size()) : "",
                   run.label, done, total, 100.0 * done / total, rate,
                   elapsed / done * (total - done));
    };
    const actor::EvalResult r = set.scenes.empty()
                                    ? actor::Evaluate(set.params, policy, set.episodes,
                                                      sim::EnvSeed(set.seed, 0, 0), progress)
                                    : actor::Evaluate(set.params, policy, set.scenes, progress);
    run.episodes = r.episodes;
    run.agent_steps_per_s = r.agent_steps_per_s;
    run.override_share = built->override_share();
    if (run.override_share >= 0) {
      logger->info("{}: the shield overrode {:.2f} % of aircraft-steps", run.label,
                   100 * run.override_share);
    }
    runs.push_back(std::move(run));
  }
  return runs;
}

std::vector<double> Values(const PolicyRun& run, const EvalMeasure& m) {
  std::vector<double> v;
  v.reserve(run.episodes.size());
  for (const auto& e : run.episodes) v.push_back(m.of(e));
  return v;
}

std::vector<PairedDiff> PairAgainstFirst(const std::vector<PolicyRun>& runs) {
  std::vector<PairedDiff> out;
  for (size_t k = 1; k < runs.size(); ++k) {
    for (const EvalMeasure& m : Measures()) {
      const std::vector<double> a = Values(runs[k], m), b = Values(runs[0], m);
      out.push_back({runs[k].label, runs[0].label, m.key, PairedTInterval(a, b)});
    }
  }
  return out;
}

std::string EvalTable(const ScenarioSet& set, const std::vector<PolicyRun>& runs) {
  std::string s = "scenario set: " + set.Describe() + "\n";
  if (runs.size() == 1) {
    const PolicyRun& r = runs[0];
    s += fmt::format("policy {}\n{:<20}{:>10} {:>9}  {:>18}\n", r.label, "", "mean", "s.e.",
                     "best100 (episode)");
    int row = 0;
    bool any_best = false;
    for (const EvalMeasure& m : Measures()) {
      const std::vector<double> v = Values(r, m);
      const bool paper = row++ < 3;
      const sim::SeriesSummary sum =
          sim::Summarize(v, 100, /*maximize=*/std::string_view(m.key) == "reward");
      any_best |= sum.best.valid;
      s += fmt::format("{:<20}{:>10} {:>9}  {}\n", m.label, Fixed(sum.mean), Fixed(sum.sem),
                       paper ? FormatBest(sum.best) : "");
    }
    std::vector<double> min_sep;
    for (const auto& e : r.episodes) min_sep.push_back(e.safety.min_separation_m);
    s += fmt::format(
        "min separation per episode: p5 {:.0f} m ({:.3f} S), median {:.0f} m ({:.3f} S)\n",
        Quantile(min_sep, 0.05), Quantile(min_sep, 0.05) / set.params.separation_m,
        Quantile(min_sep, 0.5), Quantile(min_sep, 0.5) / set.params.separation_m);
    s += fmt::format("{:.0f} agent-steps/s\n", r.agent_steps_per_s);
    if (r.override_share >= 0) {
      s += fmt::format("shield: overrode {:.2f} % of aircraft-steps\n", 100 * r.override_share);
    }
    if (!any_best) s += "(best100 needs at least 100 episodes)\n";
    return s;
  }
  for (size_t k = 0; k < runs.size(); ++k) {
    s += fmt::format("P{} = {}", k + 1, runs[k].label);
    if (runs[k].override_share >= 0) {
      s += fmt::format(" (the shield overrode {:.2f} % of aircraft-steps)",
                       100 * runs[k].override_share);
    }
    s += "\n";
  }
  s += fmt::format("{:<20}", "mean over scenarios");
  for (size_t k = 0; k < runs.size(); ++k) s += fmt::format("{:>12}", fmt::format("P{}", k + 1));
  s += "\n";
  for (const EvalMeasure& m : Measures()) {
    s += fmt::format("{:<20}", m.label);
    for (const auto& r : runs) {
      const std::vector<double> v = Values(r, m);
      s += fmt::format("{:>12}", Fixed(sim::Summarize(v, 1, false).mean));
    }
    s += "\n";
  }
  for (const double q : {0.05, 0.5}) {
    s += fmt::format("{:<20}", q < 0.1 ? "min sep p5 (x S)" : "min sep median (x S)");
    for (const auto& r : runs) {
      std::vector<double> v;
      for (const auto& e : r.episodes) v.push_back(e.safety.min_separation_frac());
      s += fmt::format("{:>12}", Fixed(Quantile(v, q)));
    }
    s += "\n";
  }
  s += "\npaired differences against P1: mean over scenarios of (P - P1), 95 % paired t interval\n";
  const std::vector<PairedDiff> diffs = PairAgainstFirst(runs);
  s += fmt::format("{:<20}", "");
  for (size_t k = 1; k < runs.size(); ++k)
    s += fmt::format("{:>36}", fmt::format("P{} - P1", k + 1));
  s += "\n";
  const size_t nm = Measures().size();
  for (size_t i = 0; i < nm; ++i) {
    s += fmt::format("{:<20}", Measures()[i].label);
    for (size_t k = 1; k < runs.size(); ++k) {
      const MeanInterval& d = diffs[(k - 1) * nm + i].diff;
      s += fmt::format("{:>36}",
                       fmt::format("{} [{}, {}]", Signed(d.mean), Signed(d.low), Signed(d.high)));
    }
    s += "\n";
  }
  return s;
}

std::string HeldoutCsv(const std::vector<PolicyRun>& runs) {
  std::string s = "policy,measure,mean,sem,ci_low,ci_high\n";
  for (const PolicyRun& r : runs) {
    for (const EvalMeasure& m : Measures()) {
      const std::vector<double> v = Values(r, m);
      const MeanInterval t = TInterval(v);
      const double sem = t.n > 1 ? t.sd / std::sqrt(t.n) : 0;
      s += fmt::format("{},{},{:.8g},{:.8g},{:.8g},{:.8g}\n", r.label, m.key, t.mean, sem, t.low,
                       t.high);
    }
  }
  return s;
}

std::string EpisodeJson(const sim::EpisodeMetrics& e) {
  const int64_t aircraft = e.steps > 0 ? e.safety.agent_steps / e.steps : 0;
  std::string s = fmt::format("\"aircraft\": {}, \"steps\": {}", aircraft, e.steps);
  for (const EvalMeasure& m : Measures())
    s += fmt::format(", \"{}\": {}", m.key, JsonNumber(m.of(e)));
  s += fmt::format(", \"los_events\": {}, \"min_separation_m\": {}", e.safety.los_events,
                   JsonNumber(e.safety.min_separation_m));
  return "{" + s + "}";
}

std::string ScenarioRowsCsv(const std::vector<PolicyRun>& runs) {
  std::string s = "scenario,policy";
  for (const EvalMeasure& m : Measures()) s += fmt::format(",{}", m.key);
  s += ",aircraft,los_events,min_separation_m\n";
  for (const PolicyRun& r : runs) {
    for (size_t k = 0; k < r.episodes.size(); ++k) {
      const sim::EpisodeMetrics& e = r.episodes[k];
      std::string label = r.label;
      if (label.find_first_of(",\"\n") != std::string::npos) {
        std::string q = "\"";
        for (const char c : label) q += c == '"' ? std::string("\"\"") : std::string(1, c);
        label = q + "\"";
      }
      s += fmt::format("{},{}", k, label);
      for (const EvalMeasure& m : Measures()) s += fmt::format(",{:.17g}", m.of(e));
      s += fmt::format(",{},{},{:.17g}\n", e.steps > 0 ? e.safety.agent_steps / e.steps : 0,
                       e.safety.los_events, e.safety.min_separation_m);
    }
  }
  return s;
}

std::string EvalJson(const ScenarioSet& set, const std::vector<PolicyRun>& runs, bool per_episode) {
  const auto members = [&](const PolicyRun& r) {
    std::string s = PolicyMembers(set, r);
    if (!per_episode) return s;
    s += ", \"per_episode\": [";
    for (size_t k = 0; k < r.episodes.size(); ++k)
      s += (k ? ", " : "") + EpisodeJson(r.episodes[k]);
    return s + "]";
  };
  if (runs.size() == 1) {
    return "{" + members(runs[0]) +
           fmt::format(", \"area_km2\": {}, \"scenarios\": {}}}\n",
                       JsonNumber(set.params.area_m2 / 1e6), JsonString(set.Describe()));
  }
  std::string s = fmt::format(
      "{{\"scenarios\": {{\"seed\": {}, \"episodes\": {}, \"profile\": \"{}\", \"aircraft\": {}, "
      "\"area_km2\": {}, \"description\": {}}}, \"interval\": \"paired t over scenarios, 95 %\", "
      "\"policies\": [",
      set.seed, set.episodes, sim::ProfileName(set.params.profile), set.params.num_aircraft,
      JsonNumber(set.params.area_m2 / 1e6), JsonString(set.Describe()));
  for (size_t k = 0; k < runs.size(); ++k) {
    s += (k ? ", {" : "{") + members(runs[k]) + "}";
  }
  s += "], \"paired\": [";
  const std::vector<PairedDiff> diffs = PairAgainstFirst(runs);
  for (size_t i = 0; i < diffs.size(); ++i) {
    const PairedDiff& d = diffs[i];
    s += fmt::format(
        "{}{{\"policy\": {}, \"against\": {}, \"measure\": \"{}\", "
        "\"mean_diff\": {}, \"ci95\": [{}, {}]}}",
        i ? ", " : "", JsonString(d.policy), JsonString(d.against), d.measure,
        JsonNumber(d.diff.mean), JsonNumber(d.diff.low), JsonNumber(d.diff.high));
  }
  s += "]}\n";
  return s;
}

}  // namespace skysep::evaluation
