#include "common/sim/reference_policies.h"

#include <algorithm>

#include "common/error.h"

namespace skysep::sim {

void NoDriftPolicy::Act(const Scene&, const Kinematics&, std::span<double> actions) {
  std::fill(actions.begin(), actions.end(), 0.0);
}

void RandomPolicy::Act(const Scene&, const Kinematics&, std::span<double> actions) {
  for (double& a : actions) a = stddev_ * rng_.Normal();
}

std::unique_ptr<Policy> MakeReferencePolicy(const std::string& name, uint64_t seed) {
  if (name == "no-drift") return std::make_unique<NoDriftPolicy>();
  if (name == "random") return std::make_unique<RandomPolicy>(seed);
  throw Error(ErrorCode::kInvalidArgument,
              "--policy = '" + name + "': must be no-drift or random (trained policies arrive "
              "with issue #4 as checkpoint:DIR)");
}

}  // namespace skysep::sim
