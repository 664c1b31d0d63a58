// Modified Voltage Potential (MVP), the geometric conflict resolver of the CD&R literature, as
// the authors' published code implements it (../shared/spec/mvp.md), departures included.
#pragma once

#include <vector>

#include "common/sim/params.h"
#include "common/sim/policy.h"

namespace skysep::sim {

// The defaults are the authors' code's MVP; mvp:SECONDS:MARGIN and mvp:bluesky
// (reference_policies.h) set the others.
struct MvpOptions {
  double lookahead_s = 300.0;      // t_lookahead (the code's constructor default)
  double margin = 1.05;            // detection: a conflict is predicted closer than S x margin
  double resolution_margin = 1.0;  // resolution: resolve to S x resolution_margin (the code: S,
                                   // iH = S - dcpa; BlueSky: its resolution factor)
};

// Per aircraft i: every j with (0 < tcpa < lookahead and dcpa < S margin) or dist < S margin
// is a conflict; the resolution velocities of all conflicts (to S x resolution_margin) are summed;
// the action is the heading and speed change from the resolved velocity back to the current one
// (the code's sign inversion, and no wrap at north). An aircraft whose remembered conflicts have
// all passed (tcpa < 0) steers back: heading change = drift, speed change = optimal - current
// speed, the optimal speed being the speed at the episode's start. Outputs are raw radians and
// m/s divided by the env's maxima, so the dynamics' clip to [-1, 1] is the code's clip.
// One departure: a conflict whose resolution is not finite (|tcpa| = 0, i.e. equal velocities
// or a relative velocity exactly perpendicular to the separation, inside S margin) adds
// nothing, where the code would produce NaN actions.
class MvpPolicy : public Policy {
 public:
  MvpPolicy(const EnvParams& params, MvpOptions options = {});
  void BeginEpisode(const Scene& scene) override;
  void Act(const Scene& scene, const Kinematics& kin, std::span<double> actions) override;

  // The raw action of the last Act for aircraft i: heading change (rad), speed change (m/s),
  // before scaling and clipping.
  double raw_heading(int i) const { return raw_[2 * static_cast<size_t>(i)]; }
  double raw_speed(int i) const { return raw_[2 * static_cast<size_t>(i) + 1]; }
  // Conflicts remembered for aircraft i (the code's past_conflicts[i]), in insertion order.
  const std::vector<int>& remembered(int i) const { return past_[static_cast<size_t>(i)]; }

 private:
  EnvParams params_;
  MvpOptions options_;
  std::vector<double> optimal_speed_;
  std::vector<std::vector<int>> past_;
  std::vector<double> raw_;
  std::vector<int> candidates_;  // scratch: the aircraft near enough to conflict with one
};

}  // namespace skysep::sim
