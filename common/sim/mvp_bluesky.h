// BlueSky's conflict resolution as its master branch runs it by default (TUDelft-CNS-ATM/bluesky
// 22fdf9e3, 2026-07-21): state-based detection (bluesky/traffic/asas/statebased.py), the
// Modified Voltage Potential resolution (asas/mvp.py, resolution factor asas_marh = 1.01 in
// asas/resolution.py) and navigation resumed past the closest point of approach (asas/pastcpa.py),
// acting through skysep's dynamics (`mvp:bluesky`).
#pragma once

#include <set>
#include <utility>
#include <vector>

#include "common/sim/params.h"
#include "common/sim/policy.h"

namespace skysep::sim {

struct BlueSkyMvpOptions {
  double lookahead_s = 300.0;       // DTLOOK (asas_dtlookahead)
  double resolution_factor = 1.01;  // RFACH (asas_marh): MVP resolves to S x this
};

// Every step, as BlueSky's traffic update does at each detection:
// - detection: pair (i, j) is in conflict when its horizontal CPA lies inside S (S = the env's
//   separation, BlueSky's ZONER), the zone is left after now and entered within the look-ahead;
// - resolution, when any conflict exists: aircraft i's velocity v_i minus the sum of MVP's dv
//   over its conflicts (mvp.py MVP(): the erratum-corrected push of the CPA to S x factor,
//   a head-on CPA nudged to 10 m sideways) gives its resolution track and speed, the speed held
//   in the env's speed range (BlueSky holds it in its performance model's);
// - resumption (PastCPA): a pair stays under resolution until it is past its CPA, out of loss
//   of separation and not "bouncing" (tracks within 30 deg and closer than S x factor);
//   aircraft i is resolving while any of its pairs is.
// A resolving aircraft steers to its resolution track and speed, the others back to their
// target at their initial speed (BlueSky's autopilot: LNAV to the waypoint, the selected speed),
// each as far as one step's heading and speed change allow (skysep turns within a step where
// BlueSky turns at a bank-limited rate).
class BlueSkyMvpPolicy : public Policy {
 public:
  BlueSkyMvpPolicy(const EnvParams& params, BlueSkyMvpOptions options = {});
  void BeginEpisode(const Scene& scene) override;
  void Act(const Scene& scene, const Kinematics& kin, std::span<double> actions) override;

  bool resolving(int i) const { return active_[static_cast<size_t>(i)]; }
  // The pairs (i, j) under resolution after the last Act, both orders, as BlueSky's resopairs.
  const std::set<std::pair<int, int>>& resolution_pairs() const { return pairs_; }
  // Aircraft i's resolution track (rad, compass) and speed (m/s) from the last step with a
  // conflict.
  double resolution_track(int i) const { return track_[static_cast<size_t>(i)]; }
  double resolution_speed(int i) const { return speed_[static_cast<size_t>(i)]; }

 private:
  EnvParams params_;
  BlueSkyMvpOptions options_;
  std::vector<double> initial_speed_, track_, speed_;
  std::vector<bool> active_;
  std::set<std::pair<int, int>> pairs_;
};

}  // namespace skysep::sim
