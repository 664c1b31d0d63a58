// MVP tuned per aircraft count and the safety-efficiency frontier (evaluation/frontier.h).
#include "evaluation/frontier.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/config.h"
#include "common/error.h"
#include "evaluation/sweep.h"
#include "tests/testing/util.h"

namespace skysep::evaluation {
namespace {

FrontierPoint Point(const std::string& label, const std::string& kind, double los, double path,
                    double los_high = 0, double path_high = 0) {
  FrontierPoint p;
  p.label = label;
  p.kind = kind;
  p.los.mean = los;
  p.extra_path.mean = path;
  p.los_vs_tuned.high = los_high;
  p.path_vs_tuned.high = path_high;
  return p;
}

TEST(FrontierTest, VerdictsAgainstTheGridAndTheTunedMvp) {
  std::vector<FrontierPoint> pts = {Point("tuned", "tuned", 0.4, 18),
                                    Point("mvp:300:1.1", "grid", 0.6, 9),
                                    Point("mvp:60:1.0", "grid", 2.0, 3),
                                    Point("mvp", "authors", 2.3, 9.4),
                                    Point("better", "policy", 0.2, 3, -0.1, -10),
                                    Point("unsure", "policy", 0.3, 17, 0.05, -1),
                                    Point("equal", "policy", 0.4, 18),
                                    Point("cheap", "policy", 2.5, 1),
                                    Point("worse", "policy", 0.7, 10)};
  JudgeFrontier(&pts);
  EXPECT_EQ(pts[0].verdict, "");
  EXPECT_EQ(pts[1].verdict, "");
  EXPECT_EQ(pts[3].verdict, "dominated by mvp:300:1.1");
  EXPECT_EQ(pts[4].verdict, "dominates the tuned MVP (paired intervals at or below 0)");
  EXPECT_EQ(pts[5].verdict, "dominates the tuned MVP by means (a paired interval reaches above 0)");
  EXPECT_EQ(pts[6].verdict, "matches the tuned MVP");
  EXPECT_EQ(pts[7].verdict, "trades");  // the least path of all, the most LoS
  EXPECT_EQ(pts[8].verdict, "dominated by mvp:300:1.1");
}

class TunedCsvTest : public ::testing::Test {
 protected:
  std::string Write(const std::string& text) {
    const std::string path = ::testing::TempDir() + "tuned_" + std::to_string(++n_) + ".csv";
    std::ofstream(path) << text;
    paths_.push_back(path);
    return path;
  }
  void TearDown() override {
    for (const auto& p : paths_) std::filesystem::remove(p);
  }
  std::string Error(const std::string& text) {
    try {
      ReadTunedMvpCsv(Write(text));
    } catch (const skysep::Error& e) {
      return e.what();
    }
    return "";
  }
  int n_ = 0;
  std::vector<std::string> paths_;
};

TEST_F(TunedCsvTest, RoundTripsAndRefusesBadRowsByLine) {
  const std::vector<TunedMvp> rows = {{20, 10000, "mvp:3600:1.15", 0.397, 200, 2000},
                                      {100, 50000, "mvp", 1.5, 50, 2000}};
  const std::string path = Write(TunedMvpCsv(rows));
  const auto back = ReadTunedMvpCsv(path);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].policy, "mvp:3600:1.15");
  EXPECT_EQ(back[1].aircraft, 100);
  EXPECT_EQ(back[1].seed, 2000u);
  EXPECT_EQ(TunedFor(back, 100, path).policy, "mvp");
  try {
    TunedFor(back, 1000, path);
    ADD_FAILURE() << "no row for 1000";
  } catch (const skysep::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no MVP tuned for 1000 aircraft (it has 20, 100)"),
              std::string::npos)
        << e.what();
  }
  const std::string header = "aircraft,area_km2,policy,los_per_aircraft_hour,episodes,seed\n";
  EXPECT_NE(Error("a,b\n").find("line 1: the header must be"), std::string::npos);
  EXPECT_NE(Error(header + "20,1e4,no-drift,0.1,10,2000\n")
                .find("line 2: policy 'no-drift' is not an MVP name"),
            std::string::npos);
  EXPECT_NE(Error(header + "20,1e4,mvp:soon,0.1,10,2000\n").find("line 2: policy 'mvp:soon'"),
            std::string::npos);
  EXPECT_NE(Error(header + "20,1e4,mvp,0.1,10,2000\n20,1e4,mvp,0.1,10,2000\n")
                .find("line 3: aircraft 20 appears twice"),
            std::string::npos);
  EXPECT_NE(Error(header + "1,1e4,mvp,0.1,10,2000\n")
                .find("line 2: aircraft = '1': must be a whole number in [2, 100000]"),
            std::string::npos);
  EXPECT_NE(Error(header + "20,nan,mvp,0.1,10,2000\n").find("area_km2 = 'nan': must be a finite"),
            std::string::npos);
  EXPECT_NE(Error(header + "20,1e4,mvp,0.1x,10,2000\n").find("los_per_aircraft_hour = '0.1x'"),
            std::string::npos);
  EXPECT_NE(Error(header + "20,1e4,mvp,0.1,10,-1\n").find("seed = '-1': must be a whole number"),
            std::string::npos);
  EXPECT_NE(Error(header + "20,1e4,mvp,0.1,10,99999999999999999999\n").find("seed = '"),
            std::string::npos);
  EXPECT_NE(
      Error(header + "20,1e4," + std::string(200, 'x') + ",0.1,10,2000\n").find("...' is not"),
      std::string::npos);
  EXPECT_NE(Error(header + "20,1e4,mvp\n").find("line 2: 3 fields, not 6"), std::string::npos);
  EXPECT_NE(Error(header).find("no rows"), std::string::npos);
}

// At each count: the tuned MVP first, the authors' MVP, the grid (without the tuned one again),
// then the policies, on one scenario set at the base density.
TEST(FrontierRunTest, EachCountHasItsTunedMvpFirstAndKeepsTheDensity) {
  FrontierPlan plan;
  plan.base = DefaultConfig();
  plan.base.mutable_env()->set_num_aircraft(10);
  plan.base.mutable_env()->set_airspace_area_m2(5e9);
  plan.base.mutable_env()->set_episode_steps(30);
  plan.aircraft = {4, 8};
  plan.tuned = {{4, 2000, "mvp:300:1.1", 0, 5, 2000}, {8, 4000, "mvp:600:1.2", 0, 5, 2000}};
  plan.lookahead = {300, 600};
  plan.margin = {1.1, 1.2};
  plan.episodes = {3};
  const auto levels = RunFrontier({ParsePolicy("no-drift")}, plan);
  ASSERT_EQ(levels.size(), 2u);
  EXPECT_EQ(levels[0].set.params.num_aircraft, 4);
  EXPECT_DOUBLE_EQ(levels[1].set.params.area_m2, 4e9);
  ASSERT_EQ(levels[1].points.size(), 1u + 1 + 3 + 1);
  EXPECT_EQ(levels[1].points[0].label, "tuned mvp:600:1.2");
  EXPECT_EQ(levels[1].points[1].kind, "authors");
  EXPECT_EQ(levels[1].points.back().label, "no-drift");
  EXPECT_NEAR(levels[1].points.back().extra_path.mean, 0.0, 1e-9);
  EXPECT_FALSE(levels[1].points.back().verdict.empty());
  const std::string csv = FrontierCsv(levels);
  EXPECT_NE(csv.find("\n8,tuned mvp:600:1.2,tuned,"), std::string::npos) << csv;
  const std::string rows = FrontierRowsCsv(levels);
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 1 + 2 * 6 * 3);
  plan.aircraft = {4, 16};
  EXPECT_THROW(RunFrontier({}, plan), skysep::Error);  // no tuned MVP for 16, before any work
  plan.aircraft = {4};
  plan.seed = 2000;  // the validation seed the tuned MVPs were chosen on
  try {
    RunFrontier({}, plan);
    ADD_FAILURE() << "the frontier ran on the tuned MVP's own validation set";
  } catch (const skysep::Error& e) {
    EXPECT_NE(std::string(e.what()).find("was tuned on these scenarios (seed 2000)"),
              std::string::npos)
        << e.what();
  }
}

// sweep --tuned-mvp: each cell evaluates the MVP tuned for its count first, as "tuned MVP";
// density cells the base count's; a count without one is refused before any cell runs.
TEST(FrontierRunTest, SweepCellsGetTheMvpTunedForTheirCount) {
  SweepPlan plan;
  plan.base = DefaultConfig();
  plan.base.mutable_env()->set_num_aircraft(4);
  plan.base.mutable_env()->set_airspace_area_m2(2e9);
  plan.base.mutable_env()->set_episode_steps(20);
  plan.aircraft = {4, 8};
  plan.density = {2};
  plan.episodes = 2;
  plan.tuned = {{4, 2000, "mvp:300:1.1", 0, 5, 2000}, {8, 4000, "mvp:600:1.2", 0, 5, 2000}};
  plan.tuned_path = "tuned.csv";
  const std::string out = ::testing::TempDir() + "sweep_tuned_" + std::to_string(::getpid());
  const auto rows = RunSweep({ParsePolicy("no-drift")}, plan, out);
  ASSERT_EQ(rows.size(), 3u * 2);
  for (size_t k = 0; k < rows.size(); k += 2) {
    EXPECT_EQ(rows[k].policy, kTunedMvpLabel);
    EXPECT_EQ(rows[k + 1].policy, "no-drift");
  }
  const std::string md = skysep::testing::ReadFile(out + "/sweep.md");
  EXPECT_NE(md.find("4 aircraft `mvp:300:1.1`; 8 aircraft `mvp:600:1.2`;"), std::string::npos)
      << md;
  EXPECT_NE(md.find("density cells use the one for 4 aircraft"), std::string::npos) << md;
  // The tuned MVP of 8 aircraft is mvp:600:1.2: its cell equals that policy evaluated alone.
  SweepPlan alone = plan;
  alone.tuned.clear();
  alone.aircraft = {8};
  alone.density.clear();
  const auto direct = RunSweep({ParsePolicy("mvp:600:1.2")}, alone, out);
  EXPECT_EQ(direct[0].measures[3].mean, rows[2].measures[3].mean);
  plan.aircraft = {4, 16};
  EXPECT_THROW(RunSweep({}, plan, out), skysep::Error);
  plan.aircraft = {4};
  plan.base.mutable_run()->set_seed(2000);  // the tuned MVPs' validation seed
  EXPECT_THROW(RunSweep({}, plan, out), skysep::Error);
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace skysep::evaluation
