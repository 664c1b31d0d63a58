#include "learner/episode_log.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "tests/testing/util.h"

namespace skysep::learner {
namespace {

namespace fs = std::filesystem;

fs::path Write(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / (name + std::to_string(::getpid()) + ".csv");
  std::ofstream(p, std::ios::trunc) << text;
  return p;
}

TEST(EpisodeLogTest, KeepsRowsUpToTheCheckpointAndReadsThemBack) {
  // The learner process's columns.
  const fs::path p = Write("episode_log_dds",
                           "episode,actor,env,policy_version,updates,reward,intrusions,drift_deg,alpha\n"
                           "1,0,0,0,0,-10.5,2.5,30,0.2\n"
                           "2,0,1,0,3,-8,1.25,20,0.2\n"
                           "3,0,0,5,9,-6,0,12.5,0.1\n"
                           "4,0,1,5,12,-5,0,11,0.1\n");
  const auto h = TruncateEpisodeLog(p.string(), 3, 150);
  ASSERT_EQ(h.size(), 3u);
  EXPECT_DOUBLE_EQ(h[0].reward, -10.5);
  EXPECT_DOUBLE_EQ(h[1].intrusions, 1.25);
  EXPECT_DOUBLE_EQ(h[2].drift_deg, 12.5);
  EXPECT_EQ(h[2].steps, 150);
  EXPECT_EQ(testing::ReadFile(p),
            "episode,actor,env,policy_version,updates,reward,intrusions,drift_deg,alpha\n"
            "1,0,0,0,0,-10.5,2.5,30,0.2\n2,0,1,0,3,-8,1.25,20,0.2\n3,0,0,5,9,-6,0,12.5,0.1\n");
  fs::remove(p);
}

TEST(EpisodeLogTest, ReadsTheSingleProcessTrainersColumnsAndSkipsACutRow) {
  const fs::path p = Write("episode_log_inproc",
                           "episode,env_steps,updates,reward,intrusions,drift_deg,alpha\n"
                           "1,150,0,-3,0.5,9,0.2\n"
                           "2,300,4,-2\n");  // cut short mid-write
  const auto h = TruncateEpisodeLog(p.string(), 5, 150);
  ASSERT_EQ(h.size(), 1u);
  EXPECT_DOUBLE_EQ(h[0].reward, -3);
  EXPECT_DOUBLE_EQ(h[0].drift_deg, 9);
  EXPECT_EQ(testing::CountLines(p), 2);
  fs::remove(p);
}

TEST(EpisodeLogTest, MissingFileGivesNoRowsAndAForeignHeaderIsAnError) {
  EXPECT_TRUE(TruncateEpisodeLog("/nonexistent/episodes.csv", 10, 150).empty());
  const fs::path p = Write("episode_log_bad", "episode,score\n1,5\n");
  try {
    TruncateEpisodeLog(p.string(), 1, 150);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no column 'reward'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(testing::ReadFile(p), "episode,score\n1,5\n");  // left as it was
  fs::remove(p);
}

}  // namespace
}  // namespace skysep::learner
