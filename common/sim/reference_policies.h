// The reference policies: the paper's (spec section 9.2) and the MVP resolver (mvp.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "common/sim/params.h"
#include "common/sim/policy.h"
#include "common/sim/rng.h"

namespace skysep::sim {

// Keeps every track and speed: each aircraft flies straight at its target, drift stays 0.
class NoDriftPolicy : public Policy {
 public:
  void Act(const Scene& scene, const Kinematics& kin, std::span<double> actions) override;
};

// Each component N(0, stddev^2) per aircraft and step (the published code: 0.33), clipped to
// [-1, 1] by the dynamics. Draws from its own RNG, so scenarios do not depend on it.
class RandomPolicy : public Policy {
 public:
  explicit RandomPolicy(uint64_t seed, double stddev = 0.33) : rng_(seed), stddev_(stddev) {}
  void Act(const Scene& scene, const Kinematics& kin, std::span<double> actions) override;

 private:
  Rng rng_;
  double stddev_;
};

// "no-drift", "random", "mvp" (look-ahead 300 s) or "mvp:SECONDS"; throws
// Error(kInvalidArgument) naming the choices otherwise. `params` sets MVP's separation minimum
// and action scaling.
std::unique_ptr<Policy> MakeReferencePolicy(const std::string& name, uint64_t seed,
                                            const EnvParams& params);

// True when `name` names a reference policy (an "mvp:" look-ahead is checked when built).
bool IsReferencePolicy(const std::string& name);

}  // namespace skysep::sim
