#include "common/sim/env.h"

#include <algorithm>

#include "common/error.h"
#include "common/sim/scenario.h"

namespace skysep::sim {

Env::Env(const EnvParams& params, uint64_t seed)
    : params_(params), rng_(seed), rewards_(static_cast<size_t>(params.num_aircraft)) {}

void Env::Reset() {
  if (params_.mixed_traffic()) {  // one extra draw only with a range: fixed-N streams unchanged
    EnvParams p = params_;
    const int span = params_.num_aircraft - params_.num_aircraft_min + 1;
    p.num_aircraft = params_.num_aircraft_min +
                     std::min(span - 1, static_cast<int>(rng_.Uniform() * span));
    scene_ = GenerateScenario(p, &rng_);
  } else {
    scene_ = GenerateScenario(params_, &rng_);
  }
  rewards_.resize(static_cast<size_t>(scene_.num_aircraft()));
  ComputeKinematics(scene_, &kin_);
  acc_.Reset();
  safety_.Begin(params_, scene_, kin_);
  step_ = 0;
}

const StepOutcome& Env::Step(std::span<const double> actions) {
  SKYSEP_CHECK(step_ >= 0 && !done(), "Env::Step needs Reset first and not after done()");
  StepDynamics(params_, actions, &scene_, &kin_);
  last_ = ComputeRewards(params_, kin_, rewards_);
  acc_.Add(last_, scene_.num_aircraft());
  safety_.Add(scene_, kin_);
  ++step_;
  return last_;
}

}  // namespace skysep::sim
