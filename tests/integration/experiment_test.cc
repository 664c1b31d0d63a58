// `skysep experiment` as a user runs it, over the all-in-one DDS runtime on a test domain: every
// run and reference writes its log and config; a larger --episodes extends finished runs; a run
// that fails (here: its checkpoint is damaged) is reported and the others go on.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "tests/integration/test_domains.h"
#include "tests/testing/util.h"

namespace {

namespace fs = std::filesystem;

using skysep::testing::CommandResult;

// Each command takes 5-40 s on two busy cores; a hang shows its output instead of a bare
// ctest timeout.
CommandResult RunSkysep(const std::string& args) {
  return skysep::testing::RunCommand(std::string(SKYSEP_BINARY) + " " + args, /*timeout_s=*/75);
}

// The episode column of a run's episodes.csv, each index once; -1 on a repeated index.
int DistinctEpisodes(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  std::set<long> seen;
  while (std::getline(in, line)) {
    if (!seen.insert(std::stol(line.substr(0, line.find(',')))).second) return -1;
  }
  return static_cast<int>(seen.size());
}

TEST(ExperimentTest, RunsExtendsAndGoesOnPastAFailedRun) {
  const fs::path dir =
      fs::temp_directory_path() / ("skysep_experiment_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string base =
      "experiment --references no-drift --seeds 3 --out " + dir.string() +
      " --set env.num_aircraft=6 --set env.episode_steps=30 --set actor.num_envs=2"
      " --set learner.batch_mode=agent_rows --set learner.batch_size=64 --set learner.hidden=32"
      " --set learner.update_every_env_steps=2 --set replay.min_size_transitions=240"
      " --set learner.checkpoint_every_updates=20 --heldout-episodes 8"
      " --set transport.domain_id=" +
      std::to_string(skysep::testing::kDomainExperiment);

  const CommandResult first =
      RunSkysep(base + " --methods abs-fnn,rel-fnn --episodes 6 --log-level warn");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  for (const char* run : {"abs-fnn-s3", "rel-fnn-s3", "no-drift-s3"}) {
    EXPECT_EQ(DistinctEpisodes(dir / run / "episodes.csv"), 6) << run << "\n" << first.output;
    EXPECT_TRUE(fs::exists(dir / run / "config.txtpb")) << run;
  }
  EXPECT_TRUE(fs::exists(dir / "rel-fnn-s3" / "checkpoint.skyckpt"));
  EXPECT_TRUE(fs::exists(dir / "rel-fnn-s3" / "replay_table.skyrt"));
  // The final policies and the reference on one held-out set, paired against the reference.
  const std::string heldout = skysep::testing::ReadFile(dir / "heldout" / "heldout.csv");
  for (const char* row :
       {"\nno-drift,reward,", "\nabs-fnn-s3,intrusions,", "\nrel-fnn-s3,los_per_aircraft_hour,"}) {
    EXPECT_NE(heldout.find(row), std::string::npos) << row << "\n" << heldout;
  }
  // Every scenario of every policy, so the paired intervals can be recomputed: 8 x 3 rows.
  const std::string rows = skysep::testing::ReadFile(dir / "heldout" / "heldout_scenarios.csv");
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 1 + 8 * 3) << rows;
  for (const char* row : {"\n0,no-drift,", "\n7,abs-fnn-s3,", "\n7,rel-fnn-s3,"}) {
    EXPECT_NE(rows.find(row), std::string::npos) << row << "\n" << rows;
  }
  const std::string heldout_md = skysep::testing::ReadFile(dir / "heldout" / "heldout.md");
  EXPECT_NE(heldout_md.find("seed 1000, 8 scenarios"), std::string::npos) << heldout_md;
  EXPECT_NE(heldout_md.find("P1 = no-drift"), std::string::npos) << heldout_md;

  // Damage one run's checkpoint; extending the experiment must refuse that run, finish the
  // others and say which failed.
  {
    std::fstream f(dir / "abs-fnn-s3" / "checkpoint.skyckpt",
                   std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.write("garbage", 7);
  }
  const CommandResult second =
      RunSkysep(base + " --methods abs-fnn,rel-fnn --episodes 10 --log-level info");
  EXPECT_EQ(second.exit_code, 1) << second.output;
  EXPECT_NE(second.output.find("abs-fnn-s3: failed"), std::string::npos) << second.output;
  EXPECT_NE(second.output.find("replay table restored"), std::string::npos) << second.output;
  EXPECT_NE(second.output.find("1 of 3 runs failed: abs-fnn-s3"), std::string::npos)
      << second.output;
  EXPECT_EQ(DistinctEpisodes(dir / "abs-fnn-s3" / "episodes.csv"), 6);
  EXPECT_EQ(DistinctEpisodes(dir / "rel-fnn-s3" / "episodes.csv"), 10) << second.output;
  EXPECT_EQ(DistinctEpisodes(dir / "no-drift-s3" / "episodes.csv"), 10);

  // Finished runs are skipped.
  fs::remove(dir / "abs-fnn-s3" / "checkpoint.skyckpt");
  fs::remove(dir / "abs-fnn-s3" / "episodes.csv");
  const CommandResult third = RunSkysep(base + " --methods rel-fnn --episodes 10");
  EXPECT_EQ(third.exit_code, 0) << third.output;
  EXPECT_NE(third.output.find("rel-fnn-s3: done (10 episodes), skipped"), std::string::npos)
      << third.output;
  EXPECT_NE(third.output.find("held-out comparison up to date"), std::string::npos) << third.output;
  // --heldout-only trains nothing: abs-fnn (its log removed above) is left out, not retrained.
  const CommandResult only =
      RunSkysep(base + " --methods abs-fnn,rel-fnn --episodes 10 --heldout-only");
  EXPECT_EQ(only.exit_code, 0) << only.output;
  EXPECT_NE(
      only.output.find("abs-fnn-s3: 0 of 10 episodes, not finished: left out (--heldout-only)"),
      std::string::npos)
      << only.output;
  EXPECT_FALSE(fs::exists(dir / "abs-fnn-s3" / "episodes.csv"));
  EXPECT_EQ(skysep::testing::ReadFile(dir / "heldout" / "policies.txt"), "no-drift\nrel-fnn-s3\n");
  fs::remove_all(dir);
}

}  // namespace
