// Helpers shared by the simulator tests.
#pragma once

#include <cmath>
#include <vector>

#include "common/sim/observation.h"
#include "common/sim/params.h"
#include "common/sim/scene.h"

namespace skysep::sim::testing {

inline EnvParams Params(pb::Profile profile, int n = 20) {
  pb::EnvConfig c;
  c.set_profile(profile);
  c.set_num_aircraft(n);
  return ResolveEnvParams(c);
}

struct Aircraft {
  double x, y, track_deg, speed, tx, ty;
};

inline Scene MakeScene(const std::vector<Aircraft>& a) {
  Scene s;
  s.Resize(static_cast<int>(a.size()));
  for (size_t i = 0; i < a.size(); ++i) {
    s.x[i] = a[i].x;
    s.y[i] = a[i].y;
    s.track[i] = a[i].track_deg * M_PI / 180.0;
    s.speed[i] = a[i].speed;
    s.target_x[i] = a[i].tx;
    s.target_y[i] = a[i].ty;
  }
  return s;
}

inline std::vector<float> Observe(ObsView view, const EnvParams& p, const Scene& s) {
  Kinematics k;
  ComputeKinematics(s, &k);
  std::vector<float> out(static_cast<size_t>(s.num_aircraft() * ObsWidth(view, p)));
  BuildObservation(view, p, s, k, out);
  return out;
}

// Rotates the whole scene clockwise by `deg` about the origin, then translates it.
inline Scene RotateTranslate(const Scene& s, double deg, double dx, double dy) {
  const double t = deg * M_PI / 180.0, c = std::cos(t), si = std::sin(t);
  Scene r = s;
  for (int i = 0; i < s.num_aircraft(); ++i) {
    r.x[i] = s.x[i] * c + s.y[i] * si + dx;
    r.y[i] = -s.x[i] * si + s.y[i] * c + dy;
    r.target_x[i] = s.target_x[i] * c + s.target_y[i] * si + dx;
    r.target_y[i] = -s.target_x[i] * si + s.target_y[i] * c + dy;
    r.track[i] = std::fmod(s.track[i] + t + 4 * M_PI, 2 * M_PI);
  }
  return r;
}

}  // namespace skysep::sim::testing
