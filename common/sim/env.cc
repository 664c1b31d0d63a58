#include "common/sim/env.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "common/error.h"
#include "common/sim/scenario.h"

namespace skysep::sim {

Env::Env(const EnvParams& params, uint64_t seed)
    : params_(params), rng_(seed), rewards_(static_cast<size_t>(params.num_aircraft)) {}

void Env::Reset() {
  if (params_.mixed_traffic()) {  // one extra draw only with a range: fixed-N streams unchanged
    EnvParams p = params_;
    const int span = params_.num_aircraft - params_.num_aircraft_min + 1;
    p.num_aircraft =
        params_.num_aircraft_min + std::min(span - 1, static_cast<int>(rng_.Uniform() * span));
    scene_ = GenerateScenario(p, &rng_);
  } else {
    scene_ = GenerateScenario(params_, &rng_);
  }
  Begin();
}

void Env::ResetTo(const Scene& scene) {
  const int n = scene.num_aircraft();
  if (n < 1 || n > params_.num_aircraft) {
    throw Error(
        ErrorCode::kInvalidArgument,
        fmt::format("a scenario of {} aircraft: this env takes 1 to {}", n, params_.num_aircraft));
  }
  for (int i = 0; i < n; ++i) {
    const double v[] = {scene.x[i],     scene.y[i],        scene.track[i],
                        scene.speed[i], scene.target_x[i], scene.target_y[i]};
    if (!std::all_of(std::begin(v), std::end(v), [](double d) { return std::isfinite(d); }) ||
        !(scene.speed[i] > 0)) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("aircraft {} of the scenario has a non-finite value or a speed "
                              "that is not positive",
                              i));
    }
  }
  scene_ = scene;
  Begin();
}

void Env::Begin() {
  rewards_.resize(static_cast<size_t>(scene_.num_aircraft()));
  ComputeKinematics(scene_, &kin_);
  acc_.Reset();
  safety_.Begin(params_, scene_, kin_);
  step_ = 0;
}

const StepOutcome& Env::Step(std::span<const double> actions) {
  SKYSEP_CHECK(step_ >= 0 && !done(), "Env::Step needs Reset first and not after done()");
  // A non-finite action would make every position NaN, and NaN distances compare as "no
  // intrusion": a diverged policy would score as perfect.
  for (size_t k = 0; k < actions.size(); ++k) {
    if (!std::isfinite(actions[k])) {
      throw Error(ErrorCode::kDiverged,
                  fmt::format("the policy's action {} of aircraft {} at step {} is {}: a "
                              "diverged policy (non-finite weights or observations)",
                              k % 2 == 0 ? "heading" : "speed", k / 2, step_, actions[k]));
    }
  }
  StepDynamics(params_, actions, &scene_, &kin_);
  last_ = ComputeRewards(params_, kin_, rewards_);
  acc_.Add(last_, scene_.num_aircraft());
  safety_.Add(scene_, kin_);
  ++step_;
  return last_;
}

}  // namespace skysep::sim
