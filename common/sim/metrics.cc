#include "common/sim/metrics.h"

#include <cmath>

namespace skysep::sim {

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
  for (size_t k = 0; k < means.size(); ++k) {
    if (!best.valid || (maximize ? means[k] > best.value : means[k] < best.value)) {
      best.valid = true;
      best.value = means[k];
      best.episode = static_cast<int64_t>(k);
    }
  }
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
