#include "common/sim/proximity.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "common/sim/dynamics.h"
#include "common/sim/metrics.h"
#include "common/sim/mvp.h"
#include "common/sim/observation.h"
#include "common/sim/rng.h"
#include "common/sim/scenario.h"
#include "tests/common/sim/sim_test_util.h"

namespace skysep::sim {
namespace {

using testing::Params;
using Mode = Proximity::Mode;

// Positions on a coarse lattice, so that many distances tie exactly (and some aircraft share a
// position).
void LatticeScene(Rng* rng, int n, int side, Eigen::ArrayXd* x, Eigen::ArrayXd* y) {
  x->resize(n);
  y->resize(n);
  for (int i = 0; i < n; ++i) {
    (*x)[i] = 1000.0 * static_cast<int>(rng->Uniform() * side);
    (*y)[i] = -500.0 * static_cast<int>(rng->Uniform() * side);
  }
}

// Uniform positions over a square holding `n` aircraft at `density` (aircraft per km^2), with
// a cluster of a tenth of them packed into one corner.
void RandomScene(Rng* rng, int n, double density, Eigen::ArrayXd* x, Eigen::ArrayXd* y) {
  const double side = std::sqrt(n / density) * 1000.0;
  x->resize(n);
  y->resize(n);
  for (int i = 0; i < n; ++i) {
    const double s = i % 10 == 0 ? 0.05 : 1.0;
    (*x)[i] = 3e5 + side * s * rng->Uniform();
    (*y)[i] = -2e5 + side * s * rng->Uniform();
  }
}

// Every other aircraft of i, sorted by (distance, index).
std::vector<int> SortedOthers(const Proximity& p, int i) {
  std::vector<int> order;
  for (int j = 0; j < p.size(); ++j) {
    if (j != i) order.push_back(j);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return p.Distance(i, a) < p.Distance(i, b); });
  return order;
}

TEST(ProximityTest, NearestIsAStableSortByDistanceInBothModes) {
  Rng rng(5);
  for (int trial = 0; trial < 120; ++trial) {
    const int n = 1 + trial % 60;
    Eigen::ArrayXd x, y;
    LatticeScene(&rng, n, 2 + trial % 7, &x, &y);
    for (const Mode mode : {Mode::kAllPairs, Mode::kGrid}) {
      Proximity p;
      p.Build(x, y, mode);
      ASSERT_EQ(p.uses_grid(), mode == Mode::kGrid);
      for (int i = 0; i < n; ++i) {
        const std::vector<int> order = SortedOthers(p, i);
        for (const int k : {1, 2, 3, 5, 16}) {
          std::vector<int> got(static_cast<size_t>(k));
          std::vector<double> d(static_cast<size_t>(k));
          p.Nearest(i, k, got.data(), d.data());
          for (int s = 0; s < k; ++s) {
            const bool real = s < static_cast<int>(order.size());
            const int want = real ? order[static_cast<size_t>(s)] : -1;
            ASSERT_EQ(got[static_cast<size_t>(s)], want)
                << "trial " << trial << " grid " << p.uses_grid() << " aircraft " << i << " k " << k
                << " slot " << s;
            EXPECT_EQ(d[static_cast<size_t>(s)], real ? p.Distance(i, want) : INFINITY);
          }
        }
      }
    }
  }
}

// The grid answers every query exactly as the all-pairs matrix does, at N = 20 to 200, at the
// training density and far denser, and on a lattice full of ties.
TEST(ProximityTest, TheGridAnswersEveryQueryAsAllPairsDo) {
  Rng rng(11);
  int checked_pairs = 0, close_pairs = 0;
  for (const int n : {20, 50, 120, 200}) {
    for (const double density : {1.0 / 500.0, 1.0 / 50.0, 1.0 / 5.0}) {
      for (int rep = 0; rep < 3; ++rep) {
        Eigen::ArrayXd x, y;
        if (rep == 2) {
          LatticeScene(&rng, n, 12, &x, &y);
        } else {
          RandomScene(&rng, n, density, &x, &y);
        }
        Proximity all, grid;
        all.Build(x, y, Mode::kAllPairs);
        grid.Build(x, y, Mode::kGrid);
        ASSERT_TRUE(grid.uses_grid());
        ASSERT_FALSE(all.uses_grid());
        EXPECT_EQ(grid.MinDistance(), all.MinDistance());
        for (const double r : {9260.0, 5000.0, 60000.0, 1e7}) {
          std::vector<uint64_t> pa, pg;
          double ma, mg;
          all.PairsWithin(r, &pa, &ma);
          grid.PairsWithin(r, &pg, &mg);
          EXPECT_EQ(pg, pa) << "n " << n << " r " << r;
          EXPECT_EQ(mg, ma);
          EXPECT_EQ(ma, all.MinDistance());
          std::vector<int> wa, wg, counts_all(static_cast<size_t>(n)),
              counts_grid(static_cast<size_t>(n));
          all.CountsWithin(r, counts_all.data());
          grid.CountsWithin(r, counts_grid.data());
          for (int i = 0; i < n; ++i) {
            all.Within(i, r, &wa);
            grid.Within(i, r, &wg);
            ASSERT_EQ(wg, wa) << "n " << n << " r " << r << " aircraft " << i;
            ASSERT_EQ(grid.CountWithin(i, r), static_cast<int>(wa.size()));
            ASSERT_EQ(counts_all[static_cast<size_t>(i)], static_cast<int>(wa.size()));
            ASSERT_EQ(counts_grid[static_cast<size_t>(i)], static_cast<int>(wa.size()))
                << "n " << n << " r " << r;
            if (r == 9260.0) close_pairs += static_cast<int>(wa.size());
          }
        }
        for (int i = 0; i < n; ++i) {
          for (int j = 0; j < n; ++j) {
            ASSERT_EQ(grid.Distance(i, j), all.Distance(i, j));
            ++checked_pairs;
          }
          for (const int k : {1, 3, 16, 40}) {
            std::vector<int> ja(static_cast<size_t>(k)), jg(static_cast<size_t>(k));
            std::vector<double> da(static_cast<size_t>(k)), dg(static_cast<size_t>(k));
            all.Nearest(i, k, ja.data(), da.data());
            grid.Nearest(i, k, jg.data(), dg.data());
            ASSERT_EQ(jg, ja) << "n " << n << " aircraft " << i << " k " << k;
            ASSERT_EQ(dg, da);
          }
        }
      }
    }
  }
  EXPECT_GT(close_pairs, 100);  // the scenes do hold intrusions
  EXPECT_GT(checked_pairs, 100000);
}

// The grid's small-k search buffers a box's candidates; a box holding more (a dense cluster
// in a wide airspace) takes the general search. Both give the all-pairs answer, and so does
// the one-pass intruder count.
TEST(ProximityTest, ADenseClusterInAWideAirspace) {
  Rng rng(23);
  const int n = 1200;
  Eigen::ArrayXd x(n), y(n);
  for (int i = 0; i < n; ++i) {
    const double side = i % 2 == 0 ? 2e3 : 6e5;  // 600 aircraft within 2 km, the rest in 600 km
    x[i] = side * rng.Uniform();
    y[i] = side * rng.Uniform();
  }
  Proximity all, grid;
  all.Build(x, y, Mode::kAllPairs);
  grid.Build(x, y, Mode::kGrid);
  ASSERT_TRUE(grid.uses_grid());
  std::vector<int> ca(static_cast<size_t>(n)), cg(static_cast<size_t>(n));
  all.CountsWithin(500.0, ca.data());
  grid.CountsWithin(500.0, cg.data());
  EXPECT_EQ(cg, ca);
  for (int i = 0; i < n; ++i) {
    for (const int k : {1, 3, 4}) {
      int ja[4], jg[4];
      double da[4], dg[4];
      all.Nearest(i, k, ja, da);
      grid.Nearest(i, k, jg, dg);
      for (int s = 0; s < k; ++s) {
        ASSERT_EQ(jg[s], ja[s]) << "aircraft " << i << " k " << k << " slot " << s;
        ASSERT_EQ(dg[s], da[s]);
      }
    }
  }
}

TEST(ProximityTest, FewAircraftAndDegenerateBoxes) {
  for (const Mode mode : {Mode::kAllPairs, Mode::kGrid}) {
    Proximity p;
    Eigen::ArrayXd x(0), y(0);
    p.Build(x, y, mode);
    EXPECT_EQ(p.MinDistance(), INFINITY);
    x.resize(1);
    y.resize(1);
    x << 5.0;
    y << 7.0;
    p.Build(x, y, mode);
    int j;
    double d;
    p.Nearest(0, 1, &j, &d);
    EXPECT_EQ(j, -1);
    EXPECT_EQ(d, INFINITY);
    EXPECT_EQ(p.CountWithin(0, 1e9), 0);
    // All on one line, and all at one point.
    x.resize(50);
    y.resize(50);
    for (int i = 0; i < 50; ++i) {
      x[i] = 100.0 * i;
      y[i] = 3.0;
    }
    p.Build(x, y, mode);
    p.Nearest(0, 1, &j, &d);
    EXPECT_EQ(j, 1);
    EXPECT_EQ(d, 100.0);
    EXPECT_EQ(p.CountWithin(25, 250.0), 4);
    EXPECT_EQ(p.MinDistance(), 100.0);
    x.setConstant(-4.0);
    y.setConstant(9.0);
    p.Build(x, y, mode);
    EXPECT_EQ(p.CountWithin(7, 1e-3), 49);
    EXPECT_EQ(p.MinDistance(), 0.0);
    int three[3];
    p.Nearest(7, 3, three);
    EXPECT_EQ(three[0], 0);
    EXPECT_EQ(three[1], 1);
    EXPECT_EQ(three[2], 2);
  }
  // A non-finite position cannot be gridded: the index answers the all-pairs way.
  Proximity p;
  Eigen::ArrayXd x = Eigen::ArrayXd::LinSpaced(60, 0, 1e5), y = Eigen::ArrayXd::Zero(60);
  x[3] = NAN;
  p.Build(x, y, Mode::kGrid);
  EXPECT_FALSE(p.uses_grid());
  EXPECT_EQ(p.CountWithin(10, 2000.0), 2);
}

// Whole episodes stepped with grid-indexed and all-pairs kinematics under MVP: the same
// actions, positions, rewards, intruders, observations (every view, both profiles) and
// measures, step by step.
TEST(ProximityTest, AGridIndexedEpisodeEqualsTheAllPairsOne) {
  for (const pb::Profile profile : {pb::PAPER, pb::ATCENV}) {
    for (const int n : {20, 60, 200}) {
      EnvParams params = Params(profile, n);
      params.area_m2 *= n / 20.0 / 1.5;  // denser than training, so conflicts come often
      Rng rng(static_cast<uint64_t>(n) + 7);
      Scene a = GenerateScenario(params, &rng), b = a;
      Kinematics ka, kb;
      ka.proximity = Mode::kGrid;
      kb.proximity = Mode::kAllPairs;
      ComputeKinematics(a, &ka);
      ComputeKinematics(b, &kb);
      ASSERT_TRUE(ka.near.uses_grid());
      MvpPolicy ma(params), mb(params);
      ma.BeginEpisode(a);
      mb.BeginEpisode(b);
      SafetyAccumulator sa, sb;
      sa.Begin(params, a, ka);
      sb.Begin(params, b, kb);
      std::vector<double> act_a(2 * static_cast<size_t>(n)), act_b(act_a.size());
      std::vector<float> ra(static_cast<size_t>(n)), rb(ra.size());
      std::vector<int> ia(static_cast<size_t>(n)), ib(ia.size());
      int intrusions = 0;
      for (int step = 0; step < 60; ++step) {
        ma.Act(a, ka, act_a);
        mb.Act(b, kb, act_b);
        ASSERT_EQ(act_a, act_b) << "step " << step;
        StepDynamics(params, act_a, &a, &ka);
        StepDynamics(params, act_b, &b, &kb);
        ASSERT_TRUE((a.x == b.x).all() && (a.y == b.y).all());
        const StepOutcome oa = ComputeRewards(params, ka, ra, ia);
        const StepOutcome ob = ComputeRewards(params, kb, rb, ib);
        ASSERT_EQ(ra, rb);
        ASSERT_EQ(ia, ib);
        EXPECT_EQ(oa.aircraft_in_conflict, ob.aircraft_in_conflict);
        intrusions += oa.aircraft_in_conflict;
        for (const ObsView view : kAllObsViews) {
          std::vector<float> oa_obs(static_cast<size_t>(n * ObsWidth(view, params)));
          std::vector<float> ob_obs(oa_obs.size());
          BuildObservation(view, params, a, ka, oa_obs);
          BuildObservation(view, params, b, kb, ob_obs);
          ASSERT_EQ(oa_obs, ob_obs) << ObsViewName(view) << " step " << step;
        }
        sa.Add(a, ka);
        sb.Add(b, kb);
      }
      EXPECT_EQ(sa.Result().los_events, sb.Result().los_events);
      EXPECT_EQ(sa.Result().min_separation_m, sb.Result().min_separation_m);
      EXPECT_GT(intrusions, 0) << "profile " << profile << " n " << n;
    }
  }
}

}  // namespace
}  // namespace skysep::sim
