// One airspace environment: a thin wrapper of episode bookkeeping around the pure step.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/sim/dynamics.h"
#include "common/sim/metrics.h"
#include "common/sim/params.h"
#include "common/sim/rng.h"
#include "common/sim/scene.h"

namespace skysep::sim {

// Scenarios come from the env's own RNG (seeded once), so one seed gives one sequence of
// scenarios whatever the policy does. Not thread-safe; one per thread.
class Env {
 public:
  Env(const EnvParams& params, uint64_t seed);

  // Draws the next scenario (with mixed traffic, first its aircraft count, uniform in
  // [num_aircraft_min, num_aircraft]). Throws Error(kInvalidArgument) when none fits.
  void Reset();
  // Starts an episode from `scene` (an imported scenario) instead of drawing one; the scenario
  // RNG is not touched. Throws Error(kInvalidArgument) for an empty scene, one with more than
  // params().num_aircraft aircraft, or one with a non-finite or non-positive-speed aircraft.
  void ResetTo(const Scene& scene);
  // Aircraft in the current scenario (params().num_aircraft unless the traffic is mixed).
  int num_aircraft() const { return scene_.num_aircraft(); }
  // Applies 2 actions per aircraft (see StepDynamics), then computes rewards and metrics of
  // the new state. Must not be called before Reset or once done(). Throws Error(kDiverged)
  // for a non-finite action, before changing anything.
  const StepOutcome& Step(std::span<const double> actions);

  bool done() const { return step_ >= params_.episode_steps; }
  int step_index() const { return step_; }
  const EnvParams& params() const { return params_; }
  const Scene& scene() const { return scene_; }
  const Kinematics& kinematics() const { return kin_; }
  // r_i of the last step, one per aircraft.
  std::span<const float> rewards() const { return rewards_; }
  // The scenario RNG, saved in checkpoints so that a resumed run draws the same scenarios.
  Rng::State rng_state() const { return rng_.GetState(); }
  void set_rng_state(const Rng::State& s) { rng_.SetState(s); }
  // The current episode's measures so far (complete once done()).
  EpisodeMetrics episode_metrics() const {
    EpisodeMetrics m = acc_.Result();
    m.safety = safety_.Result();
    return m;
  }

 private:
  void Begin();

  EnvParams params_;
  Rng rng_;
  Scene scene_;
  Kinematics kin_;
  std::vector<float> rewards_;
  StepOutcome last_;
  EpisodeAccumulator acc_;
  SafetyAccumulator safety_;
  int step_ = -1;
};

}  // namespace skysep::sim
