#include "common/sim/observation.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep::sim {

const char* ObsViewName(ObsView view) {
  switch (view) {
    case ObsView::kAbsFnn:
      return "abs_fnn";
    case ObsView::kRelFnn:
      return "rel_fnn";
    case ObsView::kAbsTokens:
      return "abs_tokens";
    case ObsView::kRelTokens:
      return "rel_tokens";
  }
  return "";
}

int ObsWidth(ObsView view, const EnvParams& p) {
  switch (view) {
    case ObsView::kAbsFnn:
      return p.obs_layout == ObsLayout::kPaper ? 19 : 18;
    case ObsView::kRelFnn:
      return 3 + 5 * kNeighbours;
    case ObsView::kAbsTokens:
      return 7;
    case ObsView::kRelTokens:
      return 8;
  }
  return 0;
}

std::vector<std::string> ObsFeatureNames(ObsView view, const EnvParams& p) {
  std::vector<std::string> f;
  const auto nb = [](int k, const char* what) { return fmt::format("n{}.{}", k, what); };
  switch (view) {
    case ObsView::kAbsFnn:
      if (p.obs_layout == ObsLayout::kPaper) {
        f = {"x", "y", "vx", "vy", "v", "sin_drift", "cos_drift"};
        for (int k = 1; k <= kNeighbours; ++k) {
          for (const char* w : {"x", "y", "vx", "vy"}) f.push_back(nb(k, w));
        }
      } else {
        f = {"sin_drift", "cos_drift"};
        for (const char* w : {"x", "y", "vx", "vy"}) {
          f.push_back(std::string("self.") + w);
          for (int k = 1; k <= kNeighbours; ++k) f.push_back(nb(k, w));
        }
      }
      break;
    case ObsView::kRelFnn:
      f = {"v", "sin_drift", "cos_drift"};
      if (p.obs_layout == ObsLayout::kPaper) {
        for (int k = 1; k <= kNeighbours; ++k) {
          for (const char* w : {"x_fwd", "y_left", "vx_fwd", "vy_left", "dist"}) {
            f.push_back(nb(k, w));
          }
        }
      } else {
        for (const char* w : {"dx_right", "dy_fwd", "dvx_right", "dvy_fwd", "dist"}) {
          for (int k = 1; k <= kNeighbours; ++k) f.push_back(nb(k, w));
        }
      }
      break;
    case ObsView::kAbsTokens:
    case ObsView::kRelTokens:
      f = {"x", "y", "vx", "vy", "v", "sin_drift", "cos_drift"};
      if (view == ObsView::kRelTokens) f.push_back("track");
      break;
  }
  return f;
}

namespace {

// [x, y, vx, vy, v, sin d, cos d] of aircraft i.
inline void OwnState(const Scene& s, const Kinematics& k, int i, float* out) {
  out[0] = static_cast<float>(s.x[i]);
  out[1] = static_cast<float>(s.y[i]);
  out[2] = static_cast<float>(k.vx[i]);
  out[3] = static_cast<float>(k.vy[i]);
  out[4] = static_cast<float>(s.speed[i]);
  out[5] = static_cast<float>(k.sin_drift[i]);
  out[6] = static_cast<float>(k.cos_drift[i]);
}

void AbsFnnPaper(const Scene& s, const Kinematics& k, float* out) {
  const int n = s.num_aircraft();
  int nb[kNeighbours];
  for (int i = 0; i < n; ++i, out += 19) {
    OwnState(s, k, i, out);
    k.near.Nearest(i, kNeighbours, nb);
    for (int m = 0; m < kNeighbours; ++m) {
      float* o = out + 7 + 4 * m;
      const int j = nb[m];
      if (j < 0) {
        o[0] = o[1] = o[2] = o[3] = 0.f;
        continue;
      }
      o[0] = static_cast<float>(s.x[j]);
      o[1] = static_cast<float>(s.y[j]);
      o[2] = static_cast<float>(k.vx[j]);
      o[3] = static_cast<float>(k.vy[j]);
    }
  }
}

void AbsFnnAtcenv(const Scene& s, const Kinematics& k, float* out) {
  const int n = s.num_aircraft();
  int idx[kNeighbours + 1];
  for (int i = 0; i < n; ++i, out += 18) {
    out[0] = static_cast<float>(k.sin_drift[i]);
    out[1] = static_cast<float>(k.cos_drift[i]);
    idx[0] = i;
    k.near.Nearest(i, kNeighbours, idx + 1);
    for (int m = 0; m <= kNeighbours; ++m) {
      const int j = idx[m];
      const bool ok = j >= 0;
      out[2 + m] = ok ? static_cast<float>(s.x[j]) : 0.f;
      out[6 + m] = ok ? static_cast<float>(s.y[j]) : 0.f;
      out[10 + m] = ok ? static_cast<float>(k.vx[j]) : 0.f;
      out[14 + m] = ok ? static_cast<float>(k.vy[j]) : 0.f;
    }
  }
}

// Relative state of j seen from i, with i's track along (sin, cos).
struct Relative {
  double fwd, right, vfwd, vright, dist;
};

inline Relative RelativeOf(const Scene& s, const Kinematics& k, int i, int j) {
  const double dx = s.x[j] - s.x[i];
  const double dy = s.y[j] - s.y[i];
  const double st = k.sin_track[i];
  const double ct = k.cos_track[i];
  const double dvx = k.vx[j] - k.vx[i];
  const double dvy = k.vy[j] - k.vy[i];
  return {dx * st + dy * ct, dx * ct - dy * st, dvx * st + dvy * ct, dvx * ct - dvy * st,
          k.near.Distance(j, i)};
}

void RelFnn(const EnvParams& p, const Scene& s, const Kinematics& k, float* out) {
  const int n = s.num_aircraft();
  const bool paper = p.obs_layout == ObsLayout::kPaper;
  int nb[kNeighbours];
  for (int i = 0; i < n; ++i, out += 18) {
    out[0] = static_cast<float>(s.speed[i]);
    out[1] = static_cast<float>(k.sin_drift[i]);
    out[2] = static_cast<float>(k.cos_drift[i]);
    k.near.Nearest(i, kNeighbours, nb);
    for (int m = 0; m < kNeighbours; ++m) {
      const int j = nb[m];
      const Relative r = j >= 0 ? RelativeOf(s, k, i, j) : Relative{0, 0, 0, 0, 0};
      if (paper) {
        float* o = out + 3 + 5 * m;
        o[0] = static_cast<float>(r.fwd);
        o[1] = static_cast<float>(-r.right);
        o[2] = static_cast<float>(r.vfwd);
        o[3] = static_cast<float>(-r.vright);
        o[4] = static_cast<float>(r.dist);
      } else {
        out[3 + m] = static_cast<float>(r.right);
        out[6 + m] = static_cast<float>(r.fwd);
        out[9 + m] = static_cast<float>(r.vright);
        out[12 + m] = static_cast<float>(r.vfwd);
        out[15 + m] = static_cast<float>(r.dist);
      }
    }
  }
}

void Tokens(const Scene& s, const Kinematics& k, bool with_track, float* out) {
  const int n = s.num_aircraft();
  const int w = with_track ? 8 : 7;
  for (int i = 0; i < n; ++i, out += w) {
    OwnState(s, k, i, out);
    if (with_track) out[7] = static_cast<float>(s.track[i]);
  }
}

}  // namespace

void BuildObservation(ObsView view, const EnvParams& p, const Scene& s, const Kinematics& k,
                      std::span<float> out) {
  SKYSEP_CHECK(out.size() == static_cast<size_t>(s.num_aircraft() * ObsWidth(view, p)),
               "observation buffer has the wrong size");
  switch (view) {
    case ObsView::kAbsFnn:
      if (p.obs_layout == ObsLayout::kPaper) {
        AbsFnnPaper(s, k, out.data());
      } else {
        AbsFnnAtcenv(s, k, out.data());
      }
      break;
    case ObsView::kRelFnn:
      RelFnn(p, s, k, out.data());
      break;
    case ObsView::kAbsTokens:
      Tokens(s, k, false, out.data());
      break;
    case ObsView::kRelTokens:
      Tokens(s, k, true, out.data());
      break;
  }
}

}  // namespace skysep::sim
