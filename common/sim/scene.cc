#include "common/sim/scene.h"

#include <cmath>

namespace skysep::sim {

namespace {
void Resize(int n, Kinematics* k) {
  k->vx.resize(n);
  k->vy.resize(n);
  k->sin_track.resize(n);
  k->cos_track.resize(n);
  k->drift.resize(n);
  k->sin_drift.resize(n);
  k->cos_drift.resize(n);
}
}  // namespace

void ComputeKinematics(const Scene& s, Kinematics* k) {
  const int n = s.num_aircraft();
  Resize(n, k);
  for (int i = 0; i < n; ++i) {
    k->sin_track[i] = std::sin(s.track[i]);
    k->cos_track[i] = std::cos(s.track[i]);
  }
  ComputeKinematicsFromTrig(s, k);
}

void ComputeKinematicsFromTrig(const Scene& s, Kinematics* k) {
  const int n = s.num_aircraft();
  Resize(n, k);
  for (int i = 0; i < n; ++i) {
    const double st = k->sin_track[i];
    const double ct = k->cos_track[i];
    k->vx[i] = s.speed[i] * st;
    k->vy[i] = s.speed[i] * ct;
    // Drift from the unit vector u to the target: sin = u x track, cos = u . track.
    const double ux = s.target_x[i] - s.x[i];
    const double uy = s.target_y[i] - s.y[i];
    const double r = std::sqrt(ux * ux + uy * uy);
    const double sd = r > 0 ? (ux * ct - uy * st) / r : 0.0;
    const double cd = r > 0 ? (uy * ct + ux * st) / r : 1.0;
    k->sin_drift[i] = sd;
    k->cos_drift[i] = cd;
    k->drift[i] = std::atan2(sd, cd);
  }
  k->near.Build(s.x, s.y, k->proximity);
}

}  // namespace skysep::sim
