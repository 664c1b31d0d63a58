#include "learner/episode_log.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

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
  const fs::path p =
      Write("episode_log_dds",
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

TEST(EpisodeLogTest, AnotherSchemaIsRefusedWhenOneIsAskedFor) {
  // The single-process trainer's columns before it wrote the one schema (kEpisodeLogHeader).
  const std::string old =
      "episode,env_steps,updates,reward,intrusions,drift_deg,alpha\n"
      "1,150,0,-3,0.5,9,0.2\n";
  const fs::path p = Write("episode_log_schema", old);
  try {
    TruncateEpisodeLog(p.string(), 1, 150, kEpisodeLogHeader);
    ADD_FAILURE() << "an older schema was accepted for appending";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("started by an older skysep"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(testing::ReadFile(p), old) << "the refused file was changed";
  const fs::path q = Write("episode_log_schema_ok",
                           std::string(kEpisodeLogHeader) + "\n1,0,0,0,0,-3,0.5,9,0.2,1.5,3.25\n");
  EXPECT_EQ(TruncateEpisodeLog(q.string(), 1, 150, kEpisodeLogHeader).size(), 1u);
  fs::remove(p);
  fs::remove(q);
}

TEST(EpisodeLogTest, ReadsTheSingleProcessTrainersColumnsAndRepairsACutLastRow) {
  const fs::path p = Write("episode_log_inproc",
                           "episode,env_steps,updates,reward,intrusions,drift_deg,alpha\n"
                           "1,150,0,-3,0.5,9,0.2\n"
                           "2,300,4,-2\n");  // cut short mid-write, after the checkpoint
  const auto h = TruncateEpisodeLog(p.string(), 1, 150);
  ASSERT_EQ(h.size(), 1u);
  EXPECT_DOUBLE_EQ(h[0].reward, -3);
  EXPECT_DOUBLE_EQ(h[0].drift_deg, 9);
  EXPECT_EQ(testing::CountLines(p), 2);
  fs::remove(p);
}

// The error of TruncateEpisodeLog, and that it left the file alone.
std::string Refusal(const fs::path& p, int64_t episodes) {
  const std::string before = fs::exists(p) ? testing::ReadFile(p) : "";
  try {
    TruncateEpisodeLog(p.string(), episodes, 150);
  } catch (const Error& e) {
    EXPECT_EQ(fs::exists(p) ? testing::ReadFile(p) : "", before) << "the log was changed";
    return e.what();
  }
  return "";
}

TEST(EpisodeLogTest, AResumeRefusesALogWithoutTheCheckpointsEpisodes) {
  EXPECT_TRUE(TruncateEpisodeLog("/nonexistent/episodes.csv", 0, 150).empty());
  EXPECT_NE(Refusal("/nonexistent/episodes.csv", 10)
                .find("is missing, but the checkpoint was "
                      "written after 10 episodes: restore it"),
            std::string::npos);
  const std::string header =
      "episode,actor,env,policy_version,updates,reward,intrusions,drift_deg\n";
  const fs::path few = Write("episode_log_few", header + "1,0,0,0,0,-1,0,1\n2,0,0,0,0,-1,0,1\n");
  EXPECT_NE(
      Refusal(few, 5).find("has 2 complete episode rows, but the checkpoint was written after "
                           "5 episodes"),
      std::string::npos);
  const fs::path gap = Write("episode_log_gap", header + "1,0,0,0,0,-1,0,1\n3,0,0,0,0,-1,0,1\n");
  EXPECT_NE(Refusal(gap, 2).find("line 3: episode 3 where episode 2 belongs: the log has a gap"),
            std::string::npos)
      << Refusal(gap, 2);
  const fs::path torn = Write("episode_log_torn", header + "1,0,0,0\n2,0,0,0,0,-1,0,1\n");
  EXPECT_NE(Refusal(torn, 2).find("line 2: a row cut short"), std::string::npos);
  const fs::path empty = Write("episode_log_empty", "");
  EXPECT_NE(Refusal(empty, 1).find("has no header"), std::string::npos);
  for (const auto& f : {few, gap, torn, empty}) fs::remove(f);
}

TEST(EpisodeLogTest, RunEventsAppendAndReadBackSkippingTornRows) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("events_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  EXPECT_TRUE(ReadRunEvents(dir.string()).empty());  // no file: no events
  AppendRunEvent(dir.string(), {120, "resume", "from the checkpoint at 400 updates"});
  AppendRunEvent(dir.string(), {120, "refill", "waits, for 8192 transitions\nthen updates"});
  { std::ofstream(dir / kEventLogFile, std::ios::app) << "13"; }  // a row cut short
  const auto events = ReadRunEvents(dir.string());
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].episode, 120);
  EXPECT_EQ(events[0].event, "resume");
  EXPECT_EQ(events[0].detail, "from the checkpoint at 400 updates");
  EXPECT_EQ(events[1].event, "refill");
  EXPECT_EQ(events[1].detail, "waits; for 8192 transitions then updates");  // one row, one field
  std::ifstream in(dir / kEventLogFile);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "episode,event,utc,detail");
  fs::remove_all(dir);
}

TEST(EpisodeLogTest, AForeignHeaderIsAnError) {
  const fs::path p = Write("episode_log_bad", "episode,score\n1,5\n");
  EXPECT_NE(Refusal(p, 1).find("no column 'reward'"), std::string::npos);
  fs::remove(p);
}

}  // namespace
}  // namespace skysep::learner
