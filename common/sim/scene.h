// The simulator's state: plain data. Units: metres (x east, y north), m/s, radians; tracks are
// compass angles (0 = north, clockwise) in [0, 2 pi).
#pragma once

#include <Eigen/Core>

#include "common/sim/geometry.h"
#include "common/sim/proximity.h"

namespace skysep::sim {

// One scenario at one instant. Each array has one entry per aircraft.
struct Scene {
  Polygon airspace;         // where aircraft were spawned; plays no role after that
  Eigen::ArrayXd x;         // position east, m
  Eigen::ArrayXd y;         // position north, m
  Eigen::ArrayXd track;     // psi, rad, compass, [0, 2 pi)
  Eigen::ArrayXd speed;     // m/s
  Eigen::ArrayXd target_x;  // m
  Eigen::ArrayXd target_y;  // m

  int num_aircraft() const { return static_cast<int>(x.size()); }
  void Resize(int n) {
    x.resize(n);
    y.resize(n);
    track.resize(n);
    speed.resize(n);
    target_x.resize(n);
    target_y.resize(n);
  }
};

// Quantities derived from a Scene that reward and observations share; a pure function of it.
struct Kinematics {
  Eigen::ArrayXd vx, vy;  // velocity east / north, m/s
  Eigen::ArrayXd sin_track, cos_track;
  Eigen::ArrayXd drift;  // bearing to target minus track, in (-pi, pi], rad
  Eigen::ArrayXd sin_drift, cos_drift;
  Proximity near;  // who is near whom (pairwise distances, nearest others)
  Proximity::Mode proximity = Proximity::Mode::kAuto;  // how `near` indexes (tests force one)
};

// Fills `out` from `scene`, reusing its storage.
void ComputeKinematics(const Scene& scene, Kinematics* out);

// ComputeKinematics for a caller that already holds sin and cos of every track in
// out->sin_track and out->cos_track (the dynamics step computes them anyway).
void ComputeKinematicsFromTrig(const Scene& scene, Kinematics* out);

}  // namespace skysep::sim
