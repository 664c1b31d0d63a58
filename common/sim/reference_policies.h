// The reference policies: the paper's (spec section 9.2) and the MVP resolver (mvp.h).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "common/sim/mvp.h"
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

// MVP's names: "mvp" (the authors' code: look-ahead 300 s, detection margin 1.05, resolution
// to the bare minimum), "mvp:SECONDS" (another look-ahead), "mvp:SECONDS:MARGIN" (MARGIN on
// detection and resolution alike, as BlueSky's resolution factor), "mvp:bluesky-params" (the
// authors' algorithm with BlueSky's values: look-ahead 300 s, detection at the bare minimum,
// resolution factor 1.01) and "mvp:bluesky" (those values; MakeReferencePolicy builds BlueSky's
// own algorithm for it, BlueSkyMvpPolicy; see docs/simulator.md). nullopt for a name that does
// not start with "mvp"; throws Error(kInvalidArgument) naming the rule for a bad one.
std::optional<MvpOptions> ParseMvpName(const std::string& name);

// "no-drift", "random" or an MVP name; throws Error(kInvalidArgument) naming the choices
// otherwise. `params` sets MVP's separation minimum and action scaling.
std::unique_ptr<Policy> MakeReferencePolicy(const std::string& name, uint64_t seed,
                                            const EnvParams& params);

// True when `name` names a reference policy (an "mvp:" name is checked when built).
bool IsReferencePolicy(const std::string& name);

}  // namespace skysep::sim
