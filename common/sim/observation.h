// Observations: pure functions of the scene, one row per aircraft, written as float32.
//
// Views (per-aircraft widths):
// - kAbsFnn, paper (Table I, 19): [x, y, vx, vy, v, sin d, cos d, then for the 3 nearest other
//   aircraft in ascending distance: x_j, y_j, vx_j, vy_j]. Earth frame, m and m/s.
// - kAbsFnn, atcenv (BasicAbs, 18): [sin d, cos d, X(4), Y(4), VX(4), VY(4)], each block = the
//   aircraft itself, then its 3 nearest others.
// - kRelFnn, paper (Table II, 18): [v, sin d, cos d, then per nearest other j: x_ij, y_ij,
//   vx_ij, vy_ij, d_ij], in the ownship frame (x forward along track, y to the left), relative
//   position and relative velocity.
// - kRelFnn, atcenv (LocalNoTrack, 18): [v, sin d, cos d, DXr(3), DYr(3), DVX(3), DVY(3),
//   D(3)], frame x to the right, y forward (spec 4.2).
// - kAbsTokens (Global, 7): [x, y, vx, vy, v, sin d, cos d] for every aircraft.
// - kRelTokens (GlobalTrack, 8): kAbsTokens plus the raw track psi in radians; the relative
//   transformer builds its pair tokens from these.
// With fewer than 3 other aircraft, the missing neighbour slots are zero (both profiles).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "common/sim/params.h"
#include "common/sim/scene.h"

namespace skysep::sim {

enum class ObsView { kAbsFnn, kRelFnn, kAbsTokens, kRelTokens };
inline constexpr ObsView kAllObsViews[] = {ObsView::kAbsFnn, ObsView::kRelFnn, ObsView::kAbsTokens,
                                           ObsView::kRelTokens};
inline constexpr int kNeighbours = 3;

const char* ObsViewName(ObsView view);
// Values per aircraft of `view` under the params' profile.
int ObsWidth(ObsView view, const EnvParams& params);
// A name per column, e.g. "x", "n1.dist".
std::vector<std::string> ObsFeatureNames(ObsView view, const EnvParams& params);

// Writes N rows of ObsWidth values into `out` (size N * width), raw (not normalised).
void BuildObservation(ObsView view, const EnvParams& params, const Scene& scene,
                      const Kinematics& kin, std::span<float> out);

}  // namespace skysep::sim
