// The robustness suite (`skysep stress`, docs/simulator.md): each condition applied
// identically to every policy on the same scenarios, reported with the tails (99th percentile
// of per-episode LoS events, 1st percentile of minimum separation, near mid-air collisions),
// not only means, each policy paired against the first.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "common/sim/policy.h"
#include "common/sim/rng.h"
#include "common/sim/scene.h"
#include "evaluation/evaluation.h"

namespace skysep::evaluation {

enum class StressKind {
  kNominal,         // the scenario set as it is
  kObsNoise,        // what the policy sees: Gaussian position and velocity errors
  kActionDelay,     // each action flown `value` decision steps after it was chosen
  kNonCooperative,  // a fraction of aircraft fly straight at their targets, ignoring the policy
  kSuperConflict,   // n aircraft on a circle converging on its centre (BlueSky's SYN SUPER)
  kDensity,         // the same aircraft in an airspace `value` times smaller
};

struct StressCondition {
  StressKind kind = StressKind::kNominal;
  double value = 0;
  std::string name;  // as given: "noise:0.1"
};

// The suite: nominal, noise:0.05/0.1/0.2, delay:1/2, noncoop:0.1/0.3, super:8/16/32/64,
// density:2/4.
std::vector<std::string> DefaultStressConditions();
// "nominal", "noise:SIGMA" (SIGMA in [0, 2], a fraction of the separation minimum),
// "delay:STEPS" (1..20), "noncoop:FRACTION" ([0, 1]), "super:N" (2..1000), "density:FACTOR"
// ((0, 100]); "all" expands to the default suite. Throws Error(kInvalidArgument) naming the
// condition, the value and the rule.
std::vector<StressCondition> ParseStressConditions(const std::vector<std::string>& names);

// Observation noise: the inner policy sees positions with N(0, pos_sigma_m^2) errors per axis
// and velocities with N(0, vel_sigma_mps^2) errors per axis, fresh every step and aircraft
// (its own stream); the aircraft fly the true state. Targets are known exactly.
class NoisyObservationPolicy : public sim::Policy {
 public:
  NoisyObservationPolicy(sim::Policy* inner, double pos_sigma_m, double vel_sigma_mps,
                         uint64_t seed);
  void BeginEpisode(const sim::Scene& scene) override;
  void Act(const sim::Scene& scene, const sim::Kinematics& kin, std::span<double> actions) override;

 private:
  void Perturb(const sim::Scene& scene);
  sim::Policy* inner_;
  double pos_sigma_m_, vel_sigma_mps_;
  sim::Rng rng_;
  sim::Scene seen_;
  sim::Kinematics seen_kin_;
};

// Action delay: the action chosen at step t is flown at step t + delay; the first `delay`
// steps of an episode fly no change (the zero action).
class DelayedActionPolicy : public sim::Policy {
 public:
  DelayedActionPolicy(sim::Policy* inner, int delay);
  void BeginEpisode(const sim::Scene& scene) override;
  void Act(const sim::Scene& scene, const sim::Kinematics& kin, std::span<double> actions) override;

 private:
  sim::Policy* inner_;
  int delay_;
  std::deque<std::vector<double>> queue_;
  std::vector<double> chosen_;
};

// Non-cooperative traffic: each episode, round(fraction x N) aircraft drawn from the policy's
// own stream (the same ones for every policy) fly the zero action (straight on, at their speed)
// whatever the inner policy chose; the others act as it chose, seeing them as usual.
class NonCooperativePolicy : public sim::Policy {
 public:
  NonCooperativePolicy(sim::Policy* inner, double fraction, uint64_t seed);
  void BeginEpisode(const sim::Scene& scene) override;
  void Act(const sim::Scene& scene, const sim::Kinematics& kin, std::span<double> actions) override;
  const std::vector<int>& straight() const { return straight_; }

 private:
  sim::Policy* inner_;
  double fraction_;
  sim::Rng rng_;
  std::vector<int> straight_;  // this episode's non-cooperative aircraft, ascending
};

// BlueSky's SYN SUPER n geometry in skysep's plane: n aircraft evenly spaced on a circle of
// radius `radius_m` (BlueSky: 0.5 deg, 55.6 km) about the origin, rotated by `rotation_rad`,
// each heading for the centre at `speed_mps`, its target ten times as far beyond the centre as
// it starts before it (so it flies through the centre with zero drift and never arrives, as
// the generator's targets, env target_scale 10).
sim::Scene SuperConflictScene(int n, double radius_m, double rotation_rad, double speed_mps);
inline constexpr double kSuperConflictRadiusM = 55597.46;  // 0.5 deg of a 6,371 km sphere

// A condition's scenario set from the nominal one: super:N makes `base.episodes` scenes (each
// rotated uniformly, one speed per scene from the speed range, from `base.seed`'s stream),
// density:F divides the airspace area by F; the others return `base`.
ScenarioSet StressScenarioSet(const StressCondition& c, const ScenarioSet& base);

// The condition's wrapper around a policy built for it (none for the scenario conditions).
// `seed` is the condition's policy-side stream: the same for every policy.
PolicyWrap StressWrap(const StressCondition& c, const sim::EnvParams& params, uint64_t seed);

struct StressResult {
  StressCondition condition;
  ScenarioSet set;
  std::vector<PolicyRun> runs;
};

// Every condition, every policy; progress logged under `logger_name`.
std::vector<StressResult> RunStress(const std::vector<PolicySpec>& specs, const ScenarioSet& base,
                                    const std::vector<StressCondition>& conditions,
                                    bool deterministic, const std::string& logger_name);

// stress.md's body: per condition, each policy's LoS events per aircraft-hour with its paired
// difference against the first policy (95 % t), the 99th percentile of per-episode LoS events,
// the 1st and 5th percentiles of minimum separation, NMAC per aircraft-hour (and their count),
// extra path pooled over the episodes (flown over progress; n/a without progress).
std::string StressTable(const std::vector<StressResult>& results);
// condition,scenario,policy,aircraft,los_events,aircraft_hours,los_per_aircraft_hour,
// min_separation_frac,nmac_events,extra_path_pct,intrusions,reward,drift_deg: one row per
// condition, policy and scenario, full precision.
std::string StressRowsCsv(const std::vector<StressResult>& results);
// condition,policy,los_per_aircraft_hour,los_diff,los_diff_low,los_diff_high,los_events_p99,
// min_separation_p1,min_separation_p5,nmac_per_aircraft_hour,nmac_events,extra_path_pct: what
// the plot reads.
std::string StressSummaryCsv(const std::vector<StressResult>& results);
// Draws out_dir/stress.png from out_dir/stress_summary.csv (python3 with matplotlib; throws
// Error(kUnavailable) saying how to install it).
void PlotStress(const std::string& out_dir);

}  // namespace skysep::evaluation
