// A safety shield around a learned policy (`shield:POLICY[:T]`): every aircraft flies the
// learned action, except those that MVP's detection finds heading for a loss of separation
// within T seconds, which fly MVP's resolution for that step.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/sim/mvp.h"
#include "common/sim/params.h"
#include "common/sim/policy.h"

namespace skysep::sim {

class ShieldPolicy : public Policy {
 public:
  // `learned` and `mvp` outlive the shield. An aircraft i is overridden when some j is closer
  // than S x margin now, or will be: 0 < tcpa < horizon_s with dcpa < S x margin (straight-line
  // prediction from the current velocities). `mvp` acts every step (its memory of conflicts
  // follows the whole scene), whichever aircraft fly its actions.
  ShieldPolicy(const EnvParams& params, Policy* learned, MvpPolicy* mvp, double horizon_s,
               double margin);
  void BeginEpisode(const Scene& scene) override;
  void Act(const Scene& scene, const Kinematics& kin, std::span<double> actions) override;

  // Aircraft-steps overridden and decided since construction.
  int64_t overridden() const { return overridden_; }
  int64_t decisions() const { return decisions_; }
  // The aircraft overridden at the last Act, ascending.
  const std::vector<int>& last_overridden() const { return last_; }

 private:
  EnvParams params_;
  Policy* learned_;
  MvpPolicy* mvp_;
  double horizon_s_, margin_;
  std::vector<double> mvp_actions_;
  std::vector<uint64_t> pairs_;
  std::vector<char> flag_;
  std::vector<int> last_;
  int64_t overridden_ = 0, decisions_ = 0;
};

}  // namespace skysep::sim
