#include "common/sim/metrics.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace skysep::sim {

namespace {
double DistanceToTarget(const Scene& s, int i) {
  const double dx = s.target_x[i] - s.x[i], dy = s.target_y[i] - s.y[i];
  return std::sqrt(dx * dx + dy * dy);  // not std::hypot: 3x slower, and no overflow here
}
}  // namespace

void SafetyAccumulator::Begin(const EnvParams& params, const Scene& s, const Kinematics& k) {
  const int n = s.num_aircraft();
  dt_s_ = params.dt_s;
  m_ = SafetyMetrics();
  m_.separation_m = params.separation_m;
  m_.nmac_radius_m = std::min(params.nmac_radius_m, params.separation_m);
  track_.assign(s.track.data(), s.track.data() + n);
  speed_.assign(s.speed.data(), s.speed.data() + n);
  to_target_.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) to_target_[static_cast<size_t>(i)] = DistanceToTarget(s, i);
  k.near.PairsWithin(m_.separation_m, &intruding_);
  NmacPairs(s, intruding_, &nmac_);
}

void SafetyAccumulator::NmacPairs(const Scene& s, const std::vector<uint64_t>& within,
                                  std::vector<uint64_t>* out) const {
  // The NMAC radius is at most the separation: its pairs are among `within`, so no other scan.
  out->clear();
  const double r2 = m_.nmac_radius_m * m_.nmac_radius_m;
  for (const uint64_t pair : within) {
    const auto i = static_cast<Eigen::Index>(pair >> 32);
    const auto j = static_cast<Eigen::Index>(pair & 0xffffffffu);
    const double dx = s.x[i] - s.x[j], dy = s.y[i] - s.y[j];
    if (dx * dx + dy * dy < r2) out->push_back(pair);
  }
}

namespace {
// Pairs of `now` not in `before`; both ascend.
int64_t Entries(const std::vector<uint64_t>& now, const std::vector<uint64_t>& before) {
  int64_t entries = 0;
  auto b = before.begin();
  for (const uint64_t pair : now) {
    while (b != before.end() && *b < pair) ++b;
    entries += b == before.end() || *b != pair;
  }
  return entries;
}
}  // namespace

void SafetyAccumulator::Add(const Scene& s, const Kinematics& k) {
  const int n = s.num_aircraft();
  SKYSEP_CHECK(static_cast<size_t>(n) == track_.size(), "SafetyAccumulator::Add needs Begin");
  // An event is a pair closer than the separation now and not before: both lists ascend.
  double min_d;
  k.near.PairsWithin(m_.separation_m, &now_, &min_d);
  m_.los_events += Entries(now_, intruding_);
  intruding_.swap(now_);
  NmacPairs(s, intruding_, &nmac_now_);
  m_.nmac_events += Entries(nmac_now_, nmac_);
  nmac_.swap(nmac_now_);
  m_.min_separation_m = std::min(m_.min_separation_m, min_d);
  for (int i = 0; i < n; ++i) {
    const size_t u = static_cast<size_t>(i);
    double dpsi = std::abs(s.track[i] - track_[u]);
    if (dpsi > M_PI) dpsi = 2 * M_PI - dpsi;
    m_.heading_change_sum_deg += dpsi * 180.0 / M_PI;
    m_.speed_change_sum_mps += std::abs(s.speed[i] - speed_[u]);
    m_.flown_m += s.speed[i] * dt_s_;  // straight-line propagation at the new speed
    const double r = DistanceToTarget(s, i);
    m_.progress_m += to_target_[u] - r;
    to_target_[u] = r;
    track_[u] = s.track[i];
    speed_[u] = s.speed[i];
  }
  m_.agent_steps += n;
  m_.aircraft_hours += n * dt_s_ / 3600.0;
}

void EpisodeAccumulator::Add(const StepOutcome& o, int num_aircraft) {
  reward_ += o.mean_reward;
  conflict_ += num_aircraft > 0 ? static_cast<double>(o.aircraft_in_conflict) / num_aircraft : 0;
  drift_ += o.mean_abs_drift;
  ++steps_;
}

EpisodeMetrics EpisodeAccumulator::Result() const {
  EpisodeMetrics m;
  m.reward = reward_;
  m.intrusions = conflict_;
  m.drift_deg = steps_ > 0 ? drift_ / steps_ * 180.0 / M_PI : 0;
  m.steps = steps_;
  return m;
}

std::vector<double> RollingMean(std::span<const double> series, int window) {
  std::vector<double> out;
  if (window <= 0 || series.size() < static_cast<size_t>(window)) return out;
  out.reserve(series.size() - static_cast<size_t>(window) + 1);
  for (size_t k = 0; k + static_cast<size_t>(window) <= series.size(); ++k) {
    double sum = 0;  // exact per window: no drift from a running sum
    for (int j = 0; j < window; ++j) sum += series[k + static_cast<size_t>(j)];
    out.push_back(sum / window);
  }
  return out;
}

RollingBest BestRollingMean(std::span<const double> series, int window, bool maximize) {
  RollingBest best;
  best.window = window;
  const std::vector<double> means = RollingMean(series, window);
  double lo = 0, hi = 0;
  for (size_t k = 0; k < means.size(); ++k) {
    if (!best.valid || (maximize ? means[k] > best.value : means[k] < best.value)) {
      best.valid = true;
      best.value = means[k];
      best.episode = static_cast<int64_t>(k);
    }
    lo = k == 0 ? means[k] : std::min(lo, means[k]);
    hi = k == 0 ? means[k] : std::max(hi, means[k]);
  }
  best.constant = best.valid && hi - lo <= 1e-9 * (1.0 + std::max(std::abs(lo), std::abs(hi)));
  return best;
}

}  // namespace skysep::sim

namespace skysep::sim {

SeriesSummary Summarize(std::span<const double> series, int window, bool maximize) {
  SeriesSummary s;
  const double n = static_cast<double>(series.size());
  if (n > 0) {
    double sum = 0;
    for (double v : series) sum += v;
    s.mean = sum / n;
    if (n > 1) {
      double ss = 0;
      for (double v : series) ss += (v - s.mean) * (v - s.mean);
      s.sem = std::sqrt(ss / (n - 1) / n);
    }
  }
  s.best = BestRollingMean(series, window, maximize);
  return s;
}

}  // namespace skysep::sim

namespace skysep::sim {

const std::vector<EpisodeMeasure>& EpisodeMeasures() {
  static const std::vector<EpisodeMeasure> kMeasures = {
      {"reward", "reward", [](const EpisodeMetrics& e) { return e.reward; }},
      {"intrusions", "intrusions", [](const EpisodeMetrics& e) { return e.intrusions; }},
      {"drift_deg", "drift_deg", [](const EpisodeMetrics& e) { return e.drift_deg; }},
      {"los_per_aircraft_hour", "LoS / ac-hour",
       [](const EpisodeMetrics& e) { return e.safety.los_per_aircraft_hour(); }},
      {"min_separation_frac", "min sep (x S)",
       [](const EpisodeMetrics& e) { return e.safety.min_separation_frac(); }},
      {"intrusion_free_share", "no-intrusion share",
       [](const EpisodeMetrics& e) { return e.intrusion_free() ? 1.0 : 0.0; }},
      {"extra_path_pct", "extra path %",
       [](const EpisodeMetrics& e) { return e.safety.extra_path_pct(); }},
      {"heading_change_deg", "|dpsi| deg/step",
       [](const EpisodeMetrics& e) { return e.safety.heading_change_deg(); }},
      {"speed_change_mps", "|dv| m/s/step",
       [](const EpisodeMetrics& e) { return e.safety.speed_change_mps(); }},
  };
  return kMeasures;
}

}  // namespace skysep::sim
