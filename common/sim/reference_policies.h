// The reference policies of the paper (spec section 9.2).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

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

// "no-drift" or "random"; throws Error(kInvalidArgument) naming the choices otherwise.
std::unique_ptr<Policy> MakeReferencePolicy(const std::string& name, uint64_t seed);

}  // namespace skysep::sim
