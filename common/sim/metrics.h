// The paper's measures (spec section 9) and its best-rolling-average convention.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/sim/dynamics.h"

namespace skysep::sim {

// One episode's measures.
struct EpisodeMetrics {
  double reward = 0;      // sum over steps of the mean over aircraft of r_i (Table VI)
  double intrusions = 0;  // sum over steps of the fraction of aircraft in conflict, i.e. the
                          // mean number of intrusion time-steps per aircraft (Table VII)
  double drift_deg = 0;   // mean over steps and aircraft of |drift|, degrees (Table VIII)
  int steps = 0;
};

// Accumulates post-step outcomes into EpisodeMetrics.
class EpisodeAccumulator {
 public:
  void Reset() { *this = EpisodeAccumulator(); }
  void Add(const StepOutcome& outcome, int num_aircraft);
  EpisodeMetrics Result() const;

 private:
  double reward_ = 0, conflict_ = 0, drift_ = 0;
  int steps_ = 0;
};

// numpy's 'valid' moving average: element k is the mean of series[k .. k + window - 1].
std::vector<double> RollingMean(std::span<const double> series, int window);

// The best (max or min) of RollingMean and the 0-based index of its window's first element
// (the paper's "episode"); the first one on ties. Invalid when the series is shorter than
// `window`.
struct RollingBest {
  bool valid = false;
  int window = 0;
  double value = 0;
  int64_t episode = 0;
};
RollingBest BestRollingMean(std::span<const double> series, int window, bool maximize);

}  // namespace skysep::sim

namespace skysep::sim {

// Mean, standard error of the mean and best rolling mean of a per-episode series.
struct SeriesSummary {
  double mean = 0;
  double sem = 0;
  RollingBest best;
};
SeriesSummary Summarize(std::span<const double> series, int window, bool maximize);

}  // namespace skysep::sim
