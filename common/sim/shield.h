// A safety shield around a learned policy (`shield:POLICY[:T]`, `actor.shield_horizon_s`): every
// aircraft flies the learned action, except those that MVP's detection finds heading for a loss
// of separation within T seconds, which fly MVP's resolution for that step.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/sim/mvp.h"
#include "common/sim/params.h"
#include "common/sim/policy.h"

namespace skysep::sim {

// The override alone, for callers that choose the learned actions themselves (the actor's
// batched inference). An aircraft i is overridden when some j is closer than S x margin now, or
// will be: 0 < tcpa < horizon_s with dcpa < S x margin (straight-line prediction from the
// current velocities), margin being the MVP's detection margin. The MVP acts every step (its
// memory of conflicts follows the whole scene), whichever aircraft fly its actions.
class Shield {
 public:
  Shield(const EnvParams& params, const MvpOptions& mvp, double horizon_s);
  void BeginEpisode(const Scene& scene);
  // Overwrites the overridden aircraft's 2 entries of `actions` (2 per aircraft) with MVP's
  // action clipped to [-1, 1], the action the dynamics fly.
  void Apply(const Scene& scene, const Kinematics& kin, std::span<double> actions);

  // Aircraft-steps overridden and decided since construction.
  int64_t overridden() const { return overridden_; }
  int64_t decisions() const { return decisions_; }
  // The aircraft overridden at the last Apply, ascending.
  const std::vector<int>& last_overridden() const { return last_; }

 private:
  EnvParams params_;
  MvpPolicy mvp_;
  double horizon_s_, margin_;
  std::vector<double> mvp_actions_;
  std::vector<uint64_t> pairs_;
  std::vector<char> flag_;
  std::vector<int> last_;
  int64_t overridden_ = 0, decisions_ = 0;
};

class ShieldPolicy : public Policy {
 public:
  // `learned` outlives the shield.
  ShieldPolicy(const EnvParams& params, Policy* learned, const MvpOptions& mvp, double horizon_s);
  void BeginEpisode(const Scene& scene) override;
  void Act(const Scene& scene, const Kinematics& kin, std::span<double> actions) override;
  const Shield& shield() const { return shield_; }

 private:
  Policy* learned_;
  Shield shield_;
};

}  // namespace skysep::sim
