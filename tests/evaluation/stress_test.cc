// The robustness suite: its conditions, wrappers and scenarios (evaluation/stress.h).
#include "evaluation/stress.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/sim/reference_policies.h"
#include "tests/common/sim/sim_test_util.h"

namespace skysep::evaluation {
namespace {

std::string ParseError(const std::string& name) {
  try {
    ParseStressConditions({name});
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    return e.what();
  }
  return "";
}

TEST(StressConditionsTest, AllIsTheSuiteAndBadOnesAreNamed) {
  const auto all = ParseStressConditions({"all"});
  ASSERT_EQ(all.size(), DefaultStressConditions().size());
  EXPECT_EQ(all[0].kind, StressKind::kNominal);
  const auto two = ParseStressConditions({"noise:0.1", "super:32"});
  EXPECT_EQ(two[0].kind, StressKind::kObsNoise);
  EXPECT_DOUBLE_EQ(two[0].value, 0.1);
  EXPECT_EQ(two[1].kind, StressKind::kSuperConflict);
  EXPECT_EQ(two[1].name, "super:32");
  EXPECT_NE(ParseError("noise:-0.1").find("'noise:-0.1': SIGMA must be in [0, 2]"),
            std::string::npos);
  EXPECT_NE(ParseError("delay:1.5").find("STEPS must be a whole number in [1, 20]"),
            std::string::npos);
  EXPECT_NE(ParseError("noncoop:2").find("FRACTION must be in [0, 1]"), std::string::npos);
  EXPECT_NE(ParseError("super:1").find("N must be a whole number in [2, 1000]"), std::string::npos);
  EXPECT_NE(ParseError("density:0").find("FACTOR must be in (0, 100]"), std::string::npos);
  EXPECT_NE(ParseError("wind:3").find("unknown kind 'wind'"), std::string::npos);
  EXPECT_NE(ParseError("noise:abc").find("'abc' is not a number"), std::string::npos);
  EXPECT_NE(ParseError("noise:0.1x").find("is not a number"), std::string::npos);
  EXPECT_NE(ParseError("noise").find("not a condition"), std::string::npos);
  EXPECT_THROW(ParseStressConditions({"nominal", "all"}), Error);  // nominal twice
}

// Records what it was shown and answers step t with actions all equal to t.
class Recorder : public sim::Policy {
 public:
  void BeginEpisode(const sim::Scene& s) override {
    begun = s;
    t = 0;
  }
  void Act(const sim::Scene& s, const sim::Kinematics& k, std::span<double> a) override {
    seen.push_back(s);
    seen_drift.push_back(k.drift[0]);
    std::fill(a.begin(), a.end(), static_cast<double>(++t));
  }
  sim::Scene begun;
  std::vector<sim::Scene> seen;
  std::vector<double> seen_drift;
  int t = 0;
};

TEST(StressWrapperTest, NoiseIsOnWhatThePolicySeesWithItsSigma) {
  const sim::Scene truth = sim::testing::MakeScene(
      {{0, 0, 0, 200, 0, 1e6}, {5000, 0, 90, 220, 1e6, 0}, {0, 9000, 180, 240, 0, -1e6}});
  sim::Kinematics k;
  sim::ComputeKinematics(truth, &k);
  Recorder inner;
  NoisyObservationPolicy noisy(&inner, 500, 10, 7);
  std::vector<double> a(6);
  noisy.BeginEpisode(truth);
  EXPECT_NE(inner.begun.x[0], truth.x[0]);
  const int steps = 4000;
  double sx = 0, sxx = 0, svx = 0;
  for (int t = 0; t < steps; ++t) {
    noisy.Act(truth, k, a);
    const sim::Scene& s = inner.seen.back();
    const double ex = s.x[1] - truth.x[1];
    sx += ex;
    sxx += ex * ex;
    const double vx = s.speed[1] * std::sin(s.track[1]) - 220;
    svx += vx * vx;
    EXPECT_EQ(s.target_x[1], truth.target_x[1]);  // targets are known exactly
  }
  EXPECT_NEAR(sx / steps, 0, 25);  // 4 sigma / sqrt(steps) = 32
  EXPECT_NEAR(std::sqrt(sxx / steps), 500, 500 * 0.05);
  EXPECT_NEAR(std::sqrt(svx / steps), 10, 10 * 0.05);
  // The kinematics it sees are its scene's: aircraft 0 seen off its track has drift.
  EXPECT_NE(inner.seen_drift.back(), 0.0);
  // One seed, one sequence of errors; sigma 0 shows the truth.
  Recorder again;
  NoisyObservationPolicy same(&again, 500, 10, 7);
  same.BeginEpisode(truth);
  same.Act(truth, k, a);
  EXPECT_EQ(again.seen[0].x[2], inner.seen[0].x[2]);
  Recorder exact;
  NoisyObservationPolicy none(&exact, 0, 0, 7);
  none.BeginEpisode(truth);
  none.Act(truth, k, a);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(exact.seen[0].x[i], truth.x[i]);
    EXPECT_NEAR(exact.seen[0].track[i], truth.track[i], 1e-12);
    EXPECT_NEAR(exact.seen[0].speed[i], truth.speed[i], 1e-9);
  }
}

TEST(StressWrapperTest, DelayedActionsFlyDStepsLate) {
  const sim::Scene s = sim::testing::MakeScene({{0, 0, 0, 200, 0, 1e6}, {0, 1, 0, 200, 0, 1e6}});
  sim::Kinematics k;
  sim::ComputeKinematics(s, &k);
  Recorder inner;
  DelayedActionPolicy delayed(&inner, 2);
  std::vector<double> a(4);
  for (int episode = 0; episode < 2; ++episode) {
    delayed.BeginEpisode(s);
    std::vector<double> flown;
    for (int t = 0; t < 5; ++t) {
      delayed.Act(s, k, a);
      EXPECT_EQ(a[0], a[3]);
      flown.push_back(a[0]);
    }
    // Chosen 1, 2, 3, 4, 5; flown 0, 0, 1, 2, 3: a new episode starts from zeros again.
    EXPECT_EQ(flown, (std::vector<double>{0, 0, 1, 2, 3})) << "episode " << episode;
  }
}

TEST(StressWrapperTest, NonCooperativeAircraftFlyStraightTheSameForEveryPolicy) {
  std::vector<sim::testing::Aircraft> ac;
  for (int i = 0; i < 10; ++i) ac.push_back({1000.0 * i, 0, 0, 200, 1000.0 * i, 1e6});
  const sim::Scene s = sim::testing::MakeScene(ac);
  sim::Kinematics k;
  sim::ComputeKinematics(s, &k);
  Recorder inner, other;
  NonCooperativePolicy a(&inner, 0.3, 11), b(&other, 0.3, 11);
  std::vector<double> act(20);
  std::vector<std::vector<int>> chosen;
  for (int episode = 0; episode < 5; ++episode) {
    a.BeginEpisode(s);
    b.BeginEpisode(s);
    ASSERT_EQ(a.straight().size(), 3u);
    EXPECT_EQ(a.straight(), b.straight());
    chosen.push_back(a.straight());
    a.Act(s, k, act);
    for (int i = 0; i < 10; ++i) {
      const bool straight = std::count(a.straight().begin(), a.straight().end(), i) > 0;
      EXPECT_EQ(act[2 * i], straight ? 0.0 : 1.0) << i;
      EXPECT_EQ(act[2 * i + 1], straight ? 0.0 : 1.0) << i;
    }
  }
  // Another draw each episode.
  EXPECT_FALSE(std::all_of(chosen.begin(), chosen.end(),
                           [&](const std::vector<int>& c) { return c == chosen[0]; }));
}

TEST(StressScenarioTest, SuperConflictsConvergeOnTheCentre) {
  const int n = 8;
  const sim::Scene s = SuperConflictScene(n, kSuperConflictRadiusM, 0.3, 225);
  sim::Kinematics k;
  sim::ComputeKinematics(s, &k);
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(std::hypot(s.x[i], s.y[i]), kSuperConflictRadiusM, 1e-6);
    EXPECT_NEAR(k.vx[i] * s.x[i] + k.vy[i] * s.y[i], -225 * kSuperConflictRadiusM, 1e-3);
    EXPECT_NEAR(k.drift[i], 0, 1e-9);
  }
  // Flown straight, every pair loses separation once: n (n - 1) / 2 events.
  ScenarioSet base;
  base.params = sim::testing::Params(pb::PAPER, 20);
  base.seed = 3;
  base.episodes = 2;
  const auto cond = ParseStressConditions({"super:8", "density:4"});
  const ScenarioSet sup = StressScenarioSet(cond[0], base);
  ASSERT_EQ(sup.scenes.size(), 2u);
  EXPECT_EQ(sup.params.num_aircraft, 8);
  EXPECT_NE(sup.scenes[0].x[0], sup.scenes[1].x[0]);  // rotated apart
  const std::vector<PolicyRun> runs = EvaluatePolicies({ParsePolicy("no-drift")}, sup, true, "t");
  for (const sim::EpisodeMetrics& e : runs[0].episodes) EXPECT_EQ(e.safety.los_events, 28);
  EXPECT_DOUBLE_EQ(StressScenarioSet(cond[1], base).params.area_m2, base.params.area_m2 / 4);
}

// With every aircraft non-cooperative, any policy flies as no-drift does; delayed, no-drift
// still does (its actions are zeros). The tables and rows carry every condition and policy.
TEST(StressRunTest, EveryAircraftNonCooperativeIsNoDrift) {
  ScenarioSet base;
  base.params = sim::testing::Params(pb::PAPER, 6);
  base.params.area_m2 = 2e9;
  base.seed = 5;
  base.episodes = 4;
  const std::vector<PolicySpec> specs = {ParsePolicy("no-drift"), ParsePolicy("mvp")};
  const auto results =
      RunStress(specs, base, ParseStressConditions({"nominal", "noncoop:1", "delay:3"}), true, "t");
  ASSERT_EQ(results.size(), 3u);
  const auto los = [](const PolicyRun& r) {
    std::vector<int64_t> v;
    for (const auto& e : r.episodes) v.push_back(e.safety.los_events);
    return v;
  };
  const auto path = [](const PolicyRun& r) {
    std::vector<double> v;
    for (const auto& e : r.episodes) v.push_back(e.safety.extra_path_pct());
    return v;
  };
  const PolicyRun& straight = results[0].runs[0];
  EXPECT_EQ(los(results[1].runs[1]), los(straight));
  EXPECT_EQ(path(results[1].runs[1]), path(straight));
  EXPECT_EQ(los(results[2].runs[0]), los(straight));
  // MVP resolves something in the nominal set, so the test can tell the two apart.
  EXPECT_NE(path(results[0].runs[1]), path(straight));
  const std::string rows = StressRowsCsv(results);
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 1 + 3 * 2 * 4);
  EXPECT_NE(rows.find("\nnoncoop:1,3,mvp,6,"), std::string::npos) << rows;
  const std::string md = StressTable(results);
  EXPECT_NE(md.find("## delay:3"), std::string::npos);
  EXPECT_NE(md.find("| mvp | "), std::string::npos);
  const std::string summary = StressSummaryCsv(results);
  EXPECT_EQ(std::count(summary.begin(), summary.end(), '\n'), 1 + 3 * 2);
}

// One seed, one result: every condition's draws (noise, non-cooperative choice, super-conflict
// rotations) come from its own stream, so a second run and a run of the condition alone give
// the same rows.
TEST(StressRunTest, AConditionDrawsTheSameAloneAndInAList) {
  ScenarioSet base;
  base.params = sim::testing::Params(pb::PAPER, 6);
  base.params.area_m2 = 2e9;
  base.seed = 9;
  base.episodes = 3;
  const std::vector<PolicySpec> specs = {ParsePolicy("mvp")};
  const auto all = ParseStressConditions({"noise:0.2", "noncoop:0.5", "super:6"});
  const std::string rows = StressRowsCsv(RunStress(specs, base, all, true, "t"));
  EXPECT_EQ(StressRowsCsv(RunStress(specs, base, all, true, "t")), rows);
  const std::string alone =
      StressRowsCsv(RunStress(specs, base, ParseStressConditions({"noncoop:0.5"}), true, "t"));
  const std::string body = alone.substr(alone.find('\n') + 1);
  EXPECT_NE(rows.find(body), std::string::npos) << alone << "\n" << rows;
}

TEST(ShieldSpecTest, ShieldNamesParseWithTheirHorizon) {
  const PolicySpec a = ParsePolicy("shield:no-drift");
  EXPECT_DOUBLE_EQ(a.shield_s, 120);
  EXPECT_EQ(a.inner, "no-drift");
  EXPECT_EQ(a.shield_mvp, kShieldMvp);
  EXPECT_EQ(PolicyLabel(a, true), "shield:no-drift");
  EXPECT_DOUBLE_EQ(ParsePolicy("shield:no-drift:60").shield_s, 60);
  const PolicySpec m = ParsePolicy("shield:mvp:300");  // an MVP name keeps its colons
  EXPECT_EQ(m.inner, "mvp:300");
  EXPECT_DOUBLE_EQ(m.shield_s, 120);
  EXPECT_EQ(ParsePolicy("safe=shield:no-drift").display, "safe");
  for (const char* bad : {"shield:", "shield:no-drift:0", "shield:no-drift:4000",
                          "shield:shield:no-drift", "shield:wander"}) {
    EXPECT_THROW(ParsePolicy(bad), Error) << bad;
  }
}

// A shielded no-drift policy on traffic that conflicts: the shield overrides some aircraft-steps
// and loses separation less often than no-drift alone.
TEST(ShieldSpecTest, AShieldedPolicyReportsItsOverridesAndResolves) {
  ScenarioSet set;
  set.params = sim::testing::Params(pb::PAPER, 10);
  set.params.area_m2 = 3e9;
  set.seed = 4;
  set.episodes = 5;
  const auto runs = EvaluatePolicies({ParsePolicy("no-drift"), ParsePolicy("shield:no-drift:300")},
                                     set, true, "t");
  EXPECT_LT(runs[0].override_share, 0);
  EXPECT_GT(runs[1].override_share, 0);
  EXPECT_LT(runs[1].override_share, 1);
  int64_t straight = 0, shielded = 0;
  for (const auto& e : runs[0].episodes) straight += e.safety.los_events;
  for (const auto& e : runs[1].episodes) shielded += e.safety.los_events;
  EXPECT_GT(straight, 0);
  EXPECT_LT(shielded, straight);
  EXPECT_NE(EvalTable(set, runs).find("shield overrode"), std::string::npos);
  EXPECT_NE(EvalJson(set, runs).find("\"shield_override_share\": "), std::string::npos);
}

}  // namespace
}  // namespace skysep::evaluation
