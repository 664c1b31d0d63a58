#include "learner/tensorboard.h"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/tfevents.h"
#include "learner/sac.h"

namespace skysep::learner {
namespace {

namespace fs = std::filesystem;

fs::path Fresh(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("skysep_tb_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// Episodes [from, to] and an update interval every 100 updates up to 100 x to.
void Train(RunTensorboard* tb, int64_t from, int64_t to) {
  for (int64_t e = from; e <= to; ++e) {
    pb::EpisodeReport r;
    r.set_reward(-static_cast<double>(e));
    r.set_intrusions(0.5);
    r.set_drift_deg(10);
    r.set_los_events(1);
    r.set_aircraft_hours(2);
    tb->OnEpisode(e, r);
    UpdateMetrics m;
    m.critic_loss = 1.0 / static_cast<double>(e);
    tb->OnUpdates(100 * e, m, 12.0, false, 3.0, 0.1);
  }
}

// Each tag's steps over every file in name order.
std::map<std::string, std::vector<int64_t>> StepsByTag(const fs::path& dir) {
  std::map<std::string, std::vector<int64_t>> out;
  for (const std::string& f : tfevents::ListEventFiles(dir.string())) {
    for (const auto& s : tfevents::ReadEventFile(f).scalars) out[s.tag].push_back(s.step);
  }
  return out;
}

TEST(RunTensorboardTest, WritesEpisodeAndUpdateScalarsUnderTheFieldsNames) {
  const fs::path run = Fresh("names");
  {
    RunTensorboard tb(run.string(), false, 0, 0);
    Train(&tb, 1, 3);
  }
  const auto files = tfevents::ListEventFiles((run / kTensorboardDir).string());
  ASSERT_EQ(files.size(), 1u);
  EXPECT_NE(fs::path(files[0]).filename().string().find("events.out.tfevents."), std::string::npos);
  std::map<std::string, std::vector<float>> values;
  for (const auto& s : tfevents::ReadEventFile(files[0]).scalars) values[s.tag].push_back(s.value);
  // rollout/ep_rew_mean is the running mean over the last 100 episodes.
  EXPECT_EQ(values["rollout/ep_rew_mean"], (std::vector<float>{-1, -1.5, -2}));
  EXPECT_EQ(values["skysep/episode/reward"], (std::vector<float>{-1, -2, -3}));
  EXPECT_EQ(values["skysep/episode/los_per_aircraft_hour"], (std::vector<float>{0.5, 0.5, 0.5}));
  EXPECT_EQ(values["train/critic_loss"].size(), 3u);
  for (const char* tag : {"train/ent_coef", "train/actor_loss", "skysep/train/q_mean",
                          "skysep/train/critic_grad_norm", "skysep/learner/updates_per_s",
                          "skysep/learner/bf16", "skysep/ao100/drift_deg"}) {
    EXPECT_EQ(values[tag].size(), 3u) << tag;
  }
  EXPECT_TRUE(IsEpisodeTag("rollout/ep_rew_mean"));
  EXPECT_FALSE(IsEpisodeTag("train/critic_loss"));
}

// A run that crashed at episode 9 and resumes from its checkpoint at episode 6 (update 600):
// the scalars past the checkpoint go from the older file, the new file goes on from there, and
// every tag's steps are strictly increasing over the files.
TEST(RunTensorboardTest, AResumeAppendsAFileWithoutDuplicatingSteps) {
  const fs::path run = Fresh("resume");
  {
    RunTensorboard tb(run.string(), false, 0, 0);
    Train(&tb, 1, 9);
  }
  {
    RunTensorboard tb(run.string(), true, 6, 600);
    for (double r : {-1.0, -2.0, -3.0, -4.0, -5.0, -6.0}) tb.Prime(r, 0.5, 10);
    Train(&tb, 7, 12);
  }
  const fs::path dir = run / kTensorboardDir;
  EXPECT_EQ(tfevents::ListEventFiles(dir.string()).size(), 2u);
  const auto steps = StepsByTag(dir);
  ASSERT_EQ(steps.at("rollout/ep_rew_mean").size(), 12u);
  ASSERT_EQ(steps.at("train/critic_loss").size(), 12u);
  for (const auto& [tag, s] : steps) {
    for (size_t i = 1; i < s.size(); ++i) EXPECT_LT(s[i - 1], s[i]) << tag << " at " << i;
  }
  // The mean after the resume covers the primed episodes: (-1 - ... - 6 - 7) / 7.
  const auto files = tfevents::ListEventFiles(dir.string());
  for (const auto& s : tfevents::ReadEventFile(files[1]).scalars) {
    if (s.tag == "rollout/ep_rew_mean" && s.step == 7) {
      EXPECT_FLOAT_EQ(s.value, -4.0f);
    }
  }
}

TEST(RunTensorboardTest, ACutTailIsTrimmedAndDamageBeforeTheEndIsNamed) {
  const fs::path run = Fresh("damage");
  {
    RunTensorboard tb(run.string(), false, 0, 0);
    Train(&tb, 1, 4);
  }
  const fs::path dir = run / kTensorboardDir;
  const std::string file = tfevents::ListEventFiles(dir.string()).at(0);
  fs::resize_file(file, fs::file_size(file) - 3);  // killed mid-write
  EXPECT_GT(TrimEventFiles(dir.string(), 4, 400), -1);
  EXPECT_NO_THROW((void)tfevents::ReadEventFile(file));  // whole records only now
  // A flipped byte in the middle is not a cut tail: the resume stops and says what to do.
  std::string bytes;
  {
    std::ifstream in(file, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  bytes[bytes.size() / 2] ^= 0x10;
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
  try {
    RunTensorboard tb(run.string(), true, 2, 200);
    ADD_FAILURE() << "a damaged event file was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kCorrupt);
    EXPECT_NE(std::string(e.what()).find("run.tensorboard = false"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace skysep::learner
