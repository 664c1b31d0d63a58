#include "evaluation/stress.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <fmt/format.h>

#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/seeds.h"
#include "common/sim/env.h"
#include "common/stats.h"
#include "evaluation/report.h"
#include "evaluation/stress_plots_py.h"

namespace skysep::evaluation {

std::vector<std::string> DefaultStressConditions() {
  return {"nominal",  "noise:0.05",  "noise:0.1",   "noise:0.2", "delay:1",
          "delay:2",  "noncoop:0.1", "noncoop:0.3", "super:8",   "super:16",
          "super:32", "super:64",    "density:2",   "density:4"};
}

std::vector<StressCondition> ParseStressConditions(const std::vector<std::string>& names) {
  std::vector<std::string> all;
  for (const std::string& n : names) {
    if (n == "all") {
      for (const std::string& d : DefaultStressConditions()) all.push_back(d);
    } else {
      all.push_back(n);
    }
  }
  if (all.empty()) {
    throw Error(ErrorCode::kInvalidArgument, "--conditions: name at least one (or all)");
  }
  std::vector<StressCondition> out;
  for (const std::string& n : all) {
    const auto bad = [&](const std::string& rule) {
      return Error(ErrorCode::kInvalidArgument, fmt::format("--conditions: '{}': {}", n, rule));
    };
    StressCondition c;
    c.name = n;
    if (n == "nominal") {
      out.push_back(c);
      continue;
    }
    const size_t colon = n.find(':');
    if (colon == std::string::npos) {
      throw bad(
          "not a condition (nominal, noise:SIGMA, delay:STEPS, noncoop:FRACTION, super:N, "
          "density:FACTOR or all)");
    }
    const std::string kind = n.substr(0, colon), arg = n.substr(colon + 1);
    double v = 0;
    size_t used = 0;
    try {
      v = std::stod(arg, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != arg.size() || !std::isfinite(v)) {
      throw bad(fmt::format("'{}' is not a number", arg));
    }
    c.value = v;
    const bool whole = v == std::floor(v);
    if (kind == "noise") {
      if (v < 0 || v > 2) throw bad("SIGMA must be in [0, 2] (a fraction of the separation)");
      c.kind = StressKind::kObsNoise;
    } else if (kind == "delay") {
      if (!whole || v < 1 || v > 20) throw bad("STEPS must be a whole number in [1, 20]");
      c.kind = StressKind::kActionDelay;
    } else if (kind == "noncoop") {
      if (v < 0 || v > 1) throw bad("FRACTION must be in [0, 1]");
      c.kind = StressKind::kNonCooperative;
    } else if (kind == "super") {
      if (!whole || v < 2 || v > 1000) throw bad("N must be a whole number in [2, 1000]");
      c.kind = StressKind::kSuperConflict;
    } else if (kind == "density") {
      if (!(v > 0) || v > 100) throw bad("FACTOR must be in (0, 100]");
      c.kind = StressKind::kDensity;
    } else {
      throw bad("unknown kind '" + kind + "' (nominal, noise, delay, noncoop, super, density)");
    }
    out.push_back(c);
  }
  for (size_t i = 0; i < out.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      if (out[i].name == out[j].name) {
        throw Error(ErrorCode::kInvalidArgument,
                    fmt::format("--conditions: '{}' is listed twice", out[i].name));
      }
    }
  }
  return out;
}

NoisyObservationPolicy::NoisyObservationPolicy(sim::Policy* inner, double pos_sigma_m,
                                               double vel_sigma_mps, uint64_t seed)
    : inner_(inner), pos_sigma_m_(pos_sigma_m), vel_sigma_mps_(vel_sigma_mps), rng_(seed) {}

void NoisyObservationPolicy::Perturb(const sim::Scene& s) {
  seen_ = s;
  for (int i = 0; i < s.num_aircraft(); ++i) {
    seen_.x[i] += pos_sigma_m_ * rng_.Normal();
    seen_.y[i] += pos_sigma_m_ * rng_.Normal();
    // Velocity east and north, each with its own error, back to track and speed.
    const double vx = s.speed[i] * std::sin(s.track[i]) + vel_sigma_mps_ * rng_.Normal();
    const double vy = s.speed[i] * std::cos(s.track[i]) + vel_sigma_mps_ * rng_.Normal();
    const double v = std::sqrt(vx * vx + vy * vy);
    if (v > 0) {
      double psi = std::atan2(vx, vy);
      if (psi < 0) psi += 2 * M_PI;
      seen_.track[i] = psi >= 2 * M_PI ? 0 : psi;
      seen_.speed[i] = v;
    }
  }
}

void NoisyObservationPolicy::BeginEpisode(const sim::Scene& scene) {
  Perturb(scene);
  inner_->BeginEpisode(seen_);
}

void NoisyObservationPolicy::Act(const sim::Scene& scene, const sim::Kinematics& kin,
                                 std::span<double> actions) {
  Perturb(scene);
  seen_kin_.proximity = kin.proximity;
  sim::ComputeKinematics(seen_, &seen_kin_);
  inner_->Act(seen_, seen_kin_, actions);
}

DelayedActionPolicy::DelayedActionPolicy(sim::Policy* inner, int delay)
    : inner_(inner), delay_(delay) {}

void DelayedActionPolicy::BeginEpisode(const sim::Scene& scene) {
  queue_.assign(static_cast<size_t>(delay_),
                std::vector<double>(static_cast<size_t>(2 * scene.num_aircraft()), 0.0));
  inner_->BeginEpisode(scene);
}

void DelayedActionPolicy::Act(const sim::Scene& scene, const sim::Kinematics& kin,
                              std::span<double> actions) {
  SKYSEP_CHECK(!queue_.empty() && queue_.front().size() == actions.size(),
               "DelayedActionPolicy::Act needs BeginEpisode for this scene");
  chosen_.assign(actions.size(), 0.0);
  inner_->Act(scene, kin, chosen_);
  std::copy(queue_.front().begin(), queue_.front().end(), actions.begin());
  queue_.pop_front();
  queue_.push_back(chosen_);
}

NonCooperativePolicy::NonCooperativePolicy(sim::Policy* inner, double fraction, uint64_t seed)
    : inner_(inner), fraction_(fraction), rng_(seed) {}

void NonCooperativePolicy::BeginEpisode(const sim::Scene& scene) {
  const int n = scene.num_aircraft();
  const int k = std::min(n, static_cast<int>(std::lround(fraction_ * n)));
  // A partial Fisher-Yates shuffle: k distinct aircraft, uniform.
  std::vector<int> order(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) order[static_cast<size_t>(i)] = i;
  for (int i = 0; i < k; ++i) {
    const int j = i + static_cast<int>(rng_.Uniform() * (n - i));
    std::swap(order[static_cast<size_t>(i)], order[static_cast<size_t>(std::min(j, n - 1))]);
  }
  straight_.assign(order.begin(), order.begin() + k);
  std::sort(straight_.begin(), straight_.end());
  inner_->BeginEpisode(scene);
}

void NonCooperativePolicy::Act(const sim::Scene& scene, const sim::Kinematics& kin,
                               std::span<double> actions) {
  inner_->Act(scene, kin, actions);
  for (const int i : straight_) {
    actions[static_cast<size_t>(2 * i)] = 0;
    actions[static_cast<size_t>(2 * i + 1)] = 0;
  }
}

sim::Scene SuperConflictScene(int n, double radius_m, double rotation_rad, double speed_mps) {
  sim::Scene s;
  s.Resize(n);
  for (int i = 0; i < n; ++i) {
    const double a = rotation_rad + 2 * M_PI * i / n;  // the aircraft's bearing from the centre
    s.x[i] = radius_m * std::sin(a);
    s.y[i] = radius_m * std::cos(a);
    double track = a + M_PI;  // toward the centre
    track = std::fmod(track, 2 * M_PI);
    if (track < 0) track += 2 * M_PI;
    s.track[i] = track;
    s.speed[i] = speed_mps;
    s.target_x[i] = -10 * s.x[i];  // never reached in an episode: as the generator's targets
    s.target_y[i] = -10 * s.y[i];
  }
  // The circle's square, as the airspace the scene was "spawned" in (no role after that).
  const double r = radius_m;
  s.airspace.vertices = {{-r, -r}, {r, -r}, {r, r}, {-r, r}};
  return s;
}

namespace {
uint64_t ConditionSeed(const StressCondition& c, uint64_t scenario_seed) {
  return seeds::Stress(scenario_seed, Fnv1a64(c.name.data(), c.name.size()));
}
}  // namespace

ScenarioSet StressScenarioSet(const StressCondition& c, const ScenarioSet& base) {
  ScenarioSet set = base;
  if (c.kind == StressKind::kSuperConflict) {
    const int n = static_cast<int>(c.value);
    sim::Rng rng(ConditionSeed(c, base.seed));
    set.scenes.clear();
    for (int e = 0; e < base.episodes; ++e) {
      const double rotation = rng.Uniform(0, 2 * M_PI);
      const double speed = rng.Uniform(base.params.min_speed_mps, base.params.max_speed_mps);
      set.scenes.push_back(SuperConflictScene(n, kSuperConflictRadiusM, rotation, speed));
    }
    set.params.num_aircraft = n;
    set.params.num_aircraft_min = 0;
    set.origin = "generated";
    set.source = fmt::format("super-conflicts of {} aircraft (seed {})", n, base.seed);
  } else if (c.kind == StressKind::kDensity) {
    set.params.area_m2 = base.params.area_m2 / c.value;
  }
  return set;
}

PolicyWrap StressWrap(const StressCondition& c, const sim::EnvParams& params, uint64_t seed) {
  const uint64_t s = ConditionSeed(c, seed);
  switch (c.kind) {
    case StressKind::kObsNoise: {
      // Position sigma x S; velocity sigma x S per minute (the error of a position predicted
      // 60 s ahead from it).
      const double pos = c.value * params.separation_m, vel = pos / 60.0;
      return [=](sim::Policy* inner) {
        return std::make_unique<NoisyObservationPolicy>(inner, pos, vel, s);
      };
    }
    case StressKind::kActionDelay: {
      const int d = static_cast<int>(c.value);
      return [=](sim::Policy* inner) { return std::make_unique<DelayedActionPolicy>(inner, d); };
    }
    case StressKind::kNonCooperative: {
      const double f = c.value;
      return
          [=](sim::Policy* inner) { return std::make_unique<NonCooperativePolicy>(inner, f, s); };
    }
    default:
      return {};
  }
}

std::vector<StressResult> RunStress(const std::vector<PolicySpec>& specs, const ScenarioSet& base,
                                    const std::vector<StressCondition>& conditions,
                                    bool deterministic, const std::string& logger_name) {
  auto logger = log::Get(logger_name);
  // Every condition's first scenario made before any is flown: a density at which the
  // scenarios cannot be generated fails the command at once, naming the condition.
  std::vector<ScenarioSet> sets;
  for (const StressCondition& c : conditions) {
    sets.push_back(StressScenarioSet(c, base));
    if (!sets.back().scenes.empty()) continue;
    try {
      sim::Env env(sets.back().params, sim::EnvSeed(sets.back().seed, 0, 0));
      env.Reset();
    } catch (const Error& e) {
      throw Error(e.code(), fmt::format("condition '{}': {}", c.name, e.what()));
    }
  }
  std::vector<StressResult> out;
  for (size_t k = 0; k < conditions.size(); ++k) {
    StressResult r;
    r.condition = conditions[k];
    r.set = sets[k];
    logger->info("condition {}/{}: {} ({})", k + 1, conditions.size(), conditions[k].name,
                 r.set.Describe());
    r.runs = EvaluatePolicies(specs, r.set, deterministic, logger_name,
                              StressWrap(conditions[k], r.set.params, base.seed));
    out.push_back(std::move(r));
  }
  return out;
}

namespace {

struct Tails {
  double los_rate = 0, los_p99 = 0, sep_p1 = 0, sep_p5 = 0, nmac_rate = 0, extra_path = 0;
  int64_t nmac = 0;
};

Tails TailsOf(const PolicyRun& run) {
  std::vector<double> los, sep, rate;
  double hours = 0;
  Tails t;
  for (const sim::EpisodeMetrics& e : run.episodes) {
    los.push_back(static_cast<double>(e.safety.los_events));
    sep.push_back(e.safety.min_separation_frac());
    rate.push_back(e.safety.los_per_aircraft_hour());
    t.nmac += e.safety.nmac_events;
    hours += e.safety.aircraft_hours;
  }
  t.los_rate = TInterval(rate).mean;
  t.los_p99 = Quantile(los, 0.99);
  t.sep_p1 = Quantile(sep, 0.01);
  t.sep_p5 = Quantile(sep, 0.05);
  t.nmac_rate = hours > 0 ? t.nmac / hours : 0;
  // Pooled over episodes (distance flown over progress, all aircraft together): a per-episode
  // ratio has no meaning when turning away leaves next to no progress (super-conflicts).
  double flown = 0, progress = 0;
  for (const sim::EpisodeMetrics& e : run.episodes) {
    flown += e.safety.flown_m;
    progress += e.safety.progress_m;
  }
  t.extra_path = progress > 0 ? 100.0 * (flown - progress) / progress
                              : std::numeric_limits<double>::quiet_NaN();
  return t;
}

std::vector<double> LosRates(const PolicyRun& run) {
  std::vector<double> v;
  for (const sim::EpisodeMetrics& e : run.episodes) v.push_back(e.safety.los_per_aircraft_hour());
  return v;
}

}  // namespace

std::string StressTable(const std::vector<StressResult>& results) {
  std::string md;
  for (const StressResult& r : results) {
    md += fmt::format("## {}\n\n{}\n\n", r.condition.name, r.set.Describe());
    const std::string base = r.runs.empty() ? "" : r.runs[0].label;
    md += fmt::format(
        "| policy | LoS / ac-hour | vs {} (95 % paired t) | LoS events p99 | min sep p1 / p5 "
        "(x S) | NMAC / ac-hour (events) | extra path % (pooled) "
        "|\n|---|---|---|---|---|---|---|\n",
        base);
    for (size_t k = 0; k < r.runs.size(); ++k) {
      const Tails t = TailsOf(r.runs[k]);
      std::string diff = "-";
      if (k > 0) {
        const MeanInterval d = PairedTInterval(LosRates(r.runs[k]), LosRates(r.runs[0]));
        diff = fmt::format("{:+.3f} [{:+.3f}, {:+.3f}]", d.mean, d.low, d.high);
      }
      md += fmt::format(
          "| {} | {:.3f} | {} | {:.2f} | {:.3f} / {:.3f} | {:.4f} ({}) | {} |\n", r.runs[k].label,
          t.los_rate, diff, t.los_p99, t.sep_p1, t.sep_p5, t.nmac_rate, t.nmac,
          std::isfinite(t.extra_path) ? fmt::format("{:.2f}", t.extra_path) : "n/a (no progress)");
    }
    for (const PolicyRun& run : r.runs) {
      if (run.override_share >= 0) {
        md += fmt::format("{}: the shield overrode {:.2f} % of aircraft-steps. ", run.label,
                          100 * run.override_share);
      }
    }
    md += "\n\n";
  }
  return md;
}

std::string StressRowsCsv(const std::vector<StressResult>& results) {
  std::string csv =
      "condition,scenario,policy,aircraft,los_events,aircraft_hours,los_per_aircraft_hour,"
      "min_separation_frac,nmac_events,extra_path_pct,intrusions,reward,drift_deg\n";
  for (const StressResult& r : results) {
    for (const PolicyRun& run : r.runs) {
      for (size_t e = 0; e < run.episodes.size(); ++e) {
        const sim::EpisodeMetrics& m = run.episodes[e];
        csv += fmt::format(
            "{},{},{},{},{},{:.17g},{:.17g},{:.17g},{},{:.17g},{:.17g},{:.17g},{:.17g}\n",
            r.condition.name, e, run.label, m.safety.agent_steps / std::max(1, m.steps),
            m.safety.los_events, m.safety.aircraft_hours, m.safety.los_per_aircraft_hour(),
            m.safety.min_separation_frac(), m.safety.nmac_events, m.safety.extra_path_pct(),
            m.intrusions, m.reward, m.drift_deg);
      }
    }
  }
  return csv;
}

std::string StressSummaryCsv(const std::vector<StressResult>& results) {
  std::string csv =
      "condition,policy,los_per_aircraft_hour,los_diff,los_diff_low,los_diff_high,"
      "los_events_p99,min_separation_p1,min_separation_p5,nmac_per_aircraft_hour,nmac_events,"
      "extra_path_pct\n";
  for (const StressResult& r : results) {
    for (size_t k = 0; k < r.runs.size(); ++k) {
      const Tails t = TailsOf(r.runs[k]);
      MeanInterval d;
      if (k > 0) d = PairedTInterval(LosRates(r.runs[k]), LosRates(r.runs[0]));
      csv +=
          fmt::format("{},{},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{},{:.8g}\n",
                      r.condition.name, r.runs[k].label, t.los_rate, d.mean, d.low, d.high,
                      t.los_p99, t.sep_p1, t.sep_p5, t.nmac_rate, t.nmac, t.extra_path);
    }
  }
  return csv;
}

void PlotStress(const std::string& out_dir) {
  RunPlotScript(kStressPlotsPy, "plot_stress", {out_dir + "/stress_summary.csv", out_dir}, out_dir);
}

}  // namespace skysep::evaluation
