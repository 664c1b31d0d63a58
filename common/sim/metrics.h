// The paper's measures (spec section 9) and its best-rolling-average convention.
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "common/sim/dynamics.h"

namespace skysep::sim {

// Safety and efficiency measures beyond the paper's three (docs/simulator.md, "Measures").
// Sums over one episode's post-step states; the derived measures are below.
struct SafetyMetrics {
  int64_t los_events = 0;     // loss-of-separation events: a pair closer than the separation in
                              // a post-step state and not in the state before (the initial
                              // state for the first step), counted once per entry
  double aircraft_hours = 0;  // N x steps x dt / 3600
  // The smallest pairwise distance over the post-step states (infinite with N < 2).
  double min_separation_m = std::numeric_limits<double>::infinity();
  double separation_m = 0;  // the separation minimum the episode ran with
  double flown_m = 0;       // path length flown, summed over aircraft
  double progress_m = 0;    // decrease of the distance to the target, summed over aircraft
  double heading_change_sum_deg = 0;  // sum over aircraft and steps of |track change|
  double speed_change_sum_mps = 0;    // sum over aircraft and steps of |speed change|
  int64_t agent_steps = 0;            // aircraft x steps
  // Near mid-air collisions: a pair closer than nmac_radius_m (EnvParams) in a post-step state
  // and not in the state before, counted once per entry, as los_events.
  int64_t nmac_events = 0;
  double nmac_radius_m = 0;

  double nmac_per_aircraft_hour() const {
    return aircraft_hours > 0 ? nmac_events / aircraft_hours : 0;
  }
  double los_per_aircraft_hour() const {
    return aircraft_hours > 0 ? los_events / aircraft_hours : 0;
  }
  double min_separation_frac() const {
    return separation_m > 0 ? min_separation_m / separation_m : 0;
  }
  // Extra path against each aircraft's straight line to its target, percent of the progress
  // made: 0 for aircraft that fly straight at their targets, whatever their speed.
  double extra_path_pct() const {
    return progress_m > 0 ? 100.0 * (flown_m - progress_m) / progress_m : 0;
  }
  double heading_change_deg() const {
    return agent_steps > 0 ? heading_change_sum_deg / agent_steps : 0;
  }
  double speed_change_mps() const {
    return agent_steps > 0 ? speed_change_sum_mps / agent_steps : 0;
  }
};

// Accumulates SafetyMetrics: Begin with the initial state, Add after every step.
class SafetyAccumulator {
 public:
  void Begin(const EnvParams& params, const Scene& scene, const Kinematics& kin);
  void Add(const Scene& scene, const Kinematics& kin);
  const SafetyMetrics& Result() const { return m_; }

 private:
  double dt_s_ = 0;
  std::vector<double> track_, speed_, to_target_;
  std::vector<uint64_t> intruding_, now_;  // pairs closer than the separation (Proximity keys)
  std::vector<uint64_t> nmac_, nmac_now_;  // of those, the pairs closer than the NMAC radius
  void NmacPairs(const Scene& scene, const std::vector<uint64_t>& within,
                 std::vector<uint64_t>* out) const;
  SafetyMetrics m_;
};

// One episode's measures.
struct EpisodeMetrics {
  double reward = 0;      // sum over steps of the mean over aircraft of r_i (Table VI)
  double intrusions = 0;  // sum over steps of the fraction of aircraft in conflict, i.e. the
                          // mean number of intrusion time-steps per aircraft (Table VII)
  double drift_deg = 0;   // mean over steps and aircraft of |drift|, degrees (Table VIII)
  int steps = 0;
  bool intrusion_free() const { return intrusions == 0; }
  SafetyMetrics safety;  // filled by Env; not logged to episodes.csv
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

// A per-episode measure by name: the one table that eval's outputs, sweep and the Python
// package's episode_metrics() share (docs/simulator.md, "Measures").
struct EpisodeMeasure {
  const char* key;    // JSON key and CSV column
  const char* label;  // table row
  double (*of)(const EpisodeMetrics&);
};
// reward, intrusions, drift_deg (the paper's), then los_per_aircraft_hour, min_separation_frac,
// intrusion_free_share, extra_path_pct, heading_change_deg, speed_change_mps.
const std::vector<EpisodeMeasure>& EpisodeMeasures();

// numpy's 'valid' moving average: element k is the mean of series[k .. k + window - 1].
std::vector<double> RollingMean(std::span<const double> series, int window);

// The best (max or min) of RollingMean and the 0-based index of its window's first element
// (the paper's "episode"); the first one on ties. Invalid when the series is shorter than
// `window`.
struct RollingBest {
  bool valid = false;
  int window = 0;
  double value = 0;
  int64_t episode = 0;  // 0-based index of the best window's first episode
  // Every window's mean is the same (to 1e-9, relative): no episode is best (e.g. the
  // no-drift policy's drift, where float noise alone would pick one).
  bool constant = false;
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
