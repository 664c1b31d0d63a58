// The report's numbers against hand-computed series, and `skysep report` on a small synthetic
// experiment directory (two seeds of one method and a reference policy).
#include "evaluation/report.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "common/error.h"
#include "tests/testing/util.h"

namespace skysep::evaluation {
namespace {

namespace fs = std::filesystem;

// A run directory: config.txtpb with `arch` and `seed`, episodes.csv of the given series (the
// learner's columns, or the reference's when `reference` names a policy).
void MakeRun(const fs::path& dir, const std::string& arch, int seed,
             const std::vector<double>& reward, const std::vector<double>& intrusions,
             const std::vector<double>& drift, const std::string& reference = "") {
  fs::create_directories(dir);
  std::ofstream(dir / "config.txtpb")
      << "run { seed: " << seed << " }\nlearner { architecture: " << arch << " }\n";
  std::ofstream csv(dir / "episodes.csv");
  if (reference.empty()) {
    csv << "episode,actor,env,policy_version,updates,reward,intrusions,drift_deg,alpha,critic_loss,"
           "wall_s\n";
    for (size_t i = 0; i < reward.size(); ++i) {
      csv << i + 1 << ",0,0,0,0," << reward[i] << "," << intrusions[i] << "," << drift[i]
          << ",0.2,1,0\n";
    }
  } else {
    std::ofstream(dir / "reference_policy.txt") << reference << "\n";
    csv << "episode,reward,intrusions,drift_deg\n";
    for (size_t i = 0; i < reward.size(); ++i) {
      csv << i + 1 << "," << reward[i] << "," << intrusions[i] << "," << drift[i] << "\n";
    }
  }
}

// `n` values of `base`, with `value` on [from, from + 100).
std::vector<double> Plateau(int n, double base, double value, int from) {
  std::vector<double> v(static_cast<size_t>(n), base);
  for (int i = from; i < from + 100 && i < n; ++i) v[static_cast<size_t>(i)] = value;
  return v;
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("skysep_report_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    // Seed 1: reward -2 on episodes 30..129 (0-based), else -10; intrusions 1 on 40..139, else 5.
    MakeRun(dir_ / "exp" / "rel-fnn-s1", "REL_FNN", 1, Plateau(150, -10, -2, 30),
            Plateau(150, 5, 1, 40), std::vector<double>(150, 3.0));
    // Seed 2: reward -4 from episode 10, intrusions 3 from 0; 160 episodes.
    MakeRun(dir_ / "exp" / "rel-fnn-s2", "REL_FNN", 2, Plateau(160, -10, -4, 10),
            Plateau(160, 5, 3, 0), std::vector<double>(160, 5.0));
    // No drift, to float noise: no window is the best.
    std::vector<double> noise(120, 0.0);
    for (size_t k = 0; k < noise.size(); ++k) noise[k] = static_cast<double>(k % 7) * 1e-18;
    MakeRun(dir_ / "exp" / "no-drift-s1", "REL_FNN", 1, std::vector<double>(120, -17.5),
            std::vector<double>(120, 17.5), noise, "no-drift");
    // Too short for a 100-episode window.
    MakeRun(dir_ / "exp" / "abs-fnn-s1", "ABS_FNN", 1, std::vector<double>(50, -9),
            std::vector<double>(50, 9), std::vector<double>(50, 9));
  }
  void TearDown() override {
    if (!HasFailure() && !std::getenv("SKYSEP_KEEP_TEST_DIR")) fs::remove_all(dir_);
  }
  fs::path dir_;
};

TEST_F(ReportTest, LoadsRunsInThePapersOrder) {
  const auto runs = LoadRuns({(dir_ / "exp").string()});
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(runs[0].method, "abs-fnn");
  EXPECT_EQ(runs[1].method, "rel-fnn");
  EXPECT_EQ(runs[1].seed, 1u);
  EXPECT_EQ(runs[2].seed, 2u);
  EXPECT_EQ(runs[3].method, "no-drift");
  EXPECT_EQ(runs[2].reward.size(), 160u);
}

TEST_F(ReportTest, AttentionVariantsAreMethodsOfTheirOwn) {
  const fs::path v = dir_ / "variants";
  const std::vector<double> r(120, -5.0), i(120, 1.0), d(120, 9.0);
  MakeRun(v / "rel-gru-s1", "REL_GRU", 1, r, i, d);
  MakeRun(v / "rel-transformer-decay-s1",
          "REL_TRANSFORMER attention_lr_decay_start_episode: 40 attention_lr_decay_end_episode: 80 "
          "attention_lr_final_scale: 0",
          1, r, i, d);
  MakeRun(v / "rel-transformer-additive-s1", "REL_TRANSFORMER attention: ADDITIVE", 1, r, i, d);
  MakeRun(v / "rel-transformer-s1", "REL_TRANSFORMER", 1, r, i, d);
  const auto runs = LoadRuns({v.string()});
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(runs[0].method, "rel-transformer");
  EXPECT_EQ(runs[1].method, "rel-transformer-additive");
  EXPECT_EQ(runs[2].method, "rel-transformer-decay");
  EXPECT_EQ(runs[3].method, "rel-gru");
  EXPECT_NE(MarkdownTables(runs, 100).find("| rel-transformer-additive | -5.0000 | - | 1 | 120 |"),
            std::string::npos)
      << MarkdownTables(runs, 100);
}

TEST_F(ReportTest, BestRollingAverageAndEpisodeAcrossSeeds) {
  const auto runs = LoadRuns({(dir_ / "exp").string()});
  const auto reward = Table(runs, Measure::kReward, 100);
  ASSERT_EQ(reward.size(), 3u);
  EXPECT_EQ(reward[0].method, "abs-fnn");
  EXPECT_EQ(reward[0].seeds, 0);  // 50 episodes: no 100-episode window
  const TableEntry& rel = reward[1];
  EXPECT_EQ(rel.seeds, 2);
  EXPECT_EQ(rel.episodes, 150);
  EXPECT_DOUBLE_EQ(rel.value_mean, -3.0);            // (-2 + -4) / 2
  EXPECT_NEAR(rel.value_sd, std::sqrt(2.0), 1e-12);  // sample sd of {-2, -4}
  EXPECT_DOUBLE_EQ(rel.episode_mean, 20.0);          // windows start at 30 and 10
  EXPECT_NEAR(rel.episode_sd, std::sqrt(200.0), 1e-12);
  EXPECT_NEAR(rel.value_low, -3.0 - 12.7062047, 1e-6);
  EXPECT_NEAR(rel.value_high, -3.0 + 12.7062047, 1e-6);
  const auto intrusions = Table(runs, Measure::kIntrusions, 100);
  EXPECT_DOUBLE_EQ(intrusions[1].value_mean, 2.0);  // minima 1 (at 40) and 3 (at 0)
  EXPECT_DOUBLE_EQ(intrusions[1].episode_mean, 20.0);
  const auto drift = Table(runs, Measure::kDrift, 100);
  EXPECT_DOUBLE_EQ(drift[1].value_mean, 4.0);  // constant 3 and 5: no best episode
  EXPECT_EQ(drift[1].seeds, 2);
  EXPECT_EQ(drift[1].episode_seeds, 0);
  EXPECT_NEAR(drift[2].value_mean, 0.0, 1e-17);
  EXPECT_EQ(drift[2].method, "no-drift");
  EXPECT_EQ(drift[2].episode_seeds, 0);
  EXPECT_EQ(reward[1].episode_seeds, 2);
  // The tables show "-" for them, and name the convention.
  const std::string md = MarkdownTables(runs, 100);
  EXPECT_NE(md.find("| no-drift | 0.0000 | - | 1 | 120 |"), std::string::npos) << md;
  EXPECT_NE(md.find("0-based: the published code's convention"), std::string::npos) << md;
}

TEST_F(ReportTest, MalformedEpisodesNameFileLineAndColumn) {
  std::ofstream(dir_ / "exp" / "rel-fnn-s1" / "episodes.csv", std::ios::app)
      << "151,0,0,0,0,oops,1,1,0,0,0\n";
  try {
    LoadRuns({(dir_ / "exp").string()});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("episodes.csv:152: column 'reward'"), std::string::npos)
        << e.what();
  }
}

TEST_F(ReportTest, AMalformedHeldoutTableNamesFileAndLine) {
  fs::create_directories(dir_ / "exp" / "heldout");
  std::ofstream(dir_ / "exp" / "heldout" / "heldout.csv")
      << "policy,measure,mean,sem,ci_low,ci_high\nmvp,reward,-4.8,0.1,-5,-4.6\nmvp,intrusions\n";
  try {
    HeldoutMarkdown({(dir_ / "exp").string()});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("heldout.csv:3: malformed row"), std::string::npos)
        << e.what();
  }
  std::ofstream(dir_ / "exp" / "heldout" / "heldout.csv")
      << "policy,measure,mean,sem,ci_low,ci_high\n"
      << "rel-fnn-s1,reward,-2,0,0,0\nrel-fnn-s2,reward,-4,0,0,0\n";
  const std::string md = HeldoutMarkdown({(dir_ / "exp").string()});
  EXPECT_NE(md.find("| rel-fnn | 2 | -3.000 [-15.706, 9.706] |"), std::string::npos) << md;
  // With per-scenario rows the paired differences against the first policy are recomputed:
  // LoS differences 0.5, 1.0, 1.5 (mean 1, sd 0.5, t(2) 4.303: +-1.242), intrusions 0, 0, 3.
  std::ofstream(dir_ / "exp" / "heldout" / "heldout_scenarios.csv")
      << "scenario,policy,reward,intrusions,los_per_aircraft_hour\n"
      << "0,mvp,-1,1,2\n1,mvp,-1,1,2\n2,mvp,-1,1,2\n"
      << "0,rel-fnn-s1,-1,1,2.5\n1,rel-fnn-s1,-1,1,3\n2,rel-fnn-s1,-1,4,3.5\n";
  const std::string paired = HeldoutMarkdown({(dir_ / "exp").string()});
  EXPECT_NE(paired.find("Paired against `mvp`"), std::string::npos) << paired;
  EXPECT_NE(paired.find("| rel-fnn-s1 | +1.000 [-0.242, +2.242] | +1.000 [-3.303, +5.303] |"),
            std::string::npos)
      << paired;
  std::ofstream(dir_ / "exp" / "heldout" / "heldout_scenarios.csv")
      << "scenario,policy,reward,intrusions,los_per_aircraft_hour\n0,mvp,-1,1,x\n";
  try {
    HeldoutMarkdown({(dir_ / "exp").string()});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("heldout_scenarios.csv:2: malformed row"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir_ / "exp" / "heldout");
}

TEST_F(ReportTest, CommandWritesTablesAndThreeFigures) {
  const fs::path out = dir_ / "report";
  const std::string cmd =
      std::string(SKYSEP_BINARY) + " report " + (dir_ / "exp").string() + " --out " + out.string();
  const skysep::testing::CommandResult r = skysep::testing::RunCommand(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string tables = skysep::testing::ReadFile(out / "tables.md");
  EXPECT_NE(tables.find("### Table VI: reward"), std::string::npos) << tables;
  EXPECT_NE(tables.find("### Table VIII"), std::string::npos) << tables;
  // Two seeds: t_{0.975, 1} = 12.706 x sd / sqrt(2) = 12.706 (value) and 127.06 (episode).
  EXPECT_NE(tables.find("| rel-fnn | -3.0000 [-15.7062, 9.7062] | 20 [-107, 147] | 2 | 150 |"),
            std::string::npos)
      << tables;
  EXPECT_NE(tables.find("| no-drift | -17.5000 | - | 1 | 120 |"), std::string::npos) << tables;
  EXPECT_NE(tables.find("| abs-fnn | n/a (fewer than 100 episodes)"), std::string::npos) << tables;
  for (const char* png : {"fig6_reward.png", "fig7_intrusions.png", "fig8_drift.png"}) {
    std::ifstream f(out / png, std::ios::binary);
    ASSERT_TRUE(f.good()) << png << "\n" << r.output;
    char sig[8] = {};
    f.read(sig, 8);
    EXPECT_EQ(std::string(sig + 1, 3), "PNG") << png;
    EXPECT_GT(fs::file_size(out / png), 10000u) << png;
  }
  EXPECT_TRUE(fs::exists(out / "report.md"));
  EXPECT_TRUE(fs::exists(out / "curves.csv"));
}

}  // namespace
}  // namespace skysep::evaluation
