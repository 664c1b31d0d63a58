#include "runtime/inproc_trainer.h"

#include <chrono>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/checkpoint_file.h"
#include "common/config.h"
#include "common/error.h"
#include "common/sim/params.h"
#include "common/torch_runtime.h"
#include "learner/checkpoint.h"
#include "learner/episode_log.h"
#include "replay/service.h"
#include "replay/table_file.h"
#include "runtime/table_start.h"

namespace skysep::runtime {
namespace {

using learner::CheckpointMeta;
using learner::kCheckpointFile;
using learner::ReadCheckpointMeta;

// A tiny but complete run: 6 aircraft, 20-step episodes, small batches and networks.
pb::Config TinyConfig(const std::string& dir, pb::Architecture arch) {
  pb::Config c = DefaultConfig();
  c.mutable_run()->set_out_dir(dir);
  c.mutable_run()->set_run_id("tiny");
  c.mutable_run()->set_episodes(4);
  c.mutable_env()->set_num_aircraft(6);
  c.mutable_env()->set_episode_steps(20);
  c.mutable_actor()->set_num_envs(2);
  c.mutable_learner()->set_architecture(arch);
  c.mutable_learner()->set_batch_mode(pb::AGENT_ROWS);
  c.mutable_learner()->set_batch_size(32);
  c.mutable_learner()->set_hidden(32);
  c.mutable_learner()->set_update_every_env_steps(2);
  c.mutable_replay()->set_min_size_transitions(60);
  return c;
}

class TrainerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SetTorchThreads(1);
    dir_ = std::filesystem::temp_directory_path() /
           ("skysep_trainer_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Csv(const std::string& run) const {
    std::ifstream in(dir_ / run / "episodes.csv");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::filesystem::path dir_;
};

int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

TEST_F(TrainerTest, RunWritesEpisodesConfigAndCheckpoint) {
  const pb::Config c = TinyConfig(dir_.string(), pb::REL_TRANSFORMER);
  InprocTrainer t(c, (dir_ / "tiny").string(), false);
  t.Run(nullptr);
  EXPECT_EQ(t.counters().episodes, 4);
  EXPECT_EQ(t.counters().env_steps, 80);
  EXPECT_GT(t.counters().updates, 0);
  EXPECT_EQ(Lines(Csv("tiny")), 5);  // header + 4 episodes
  EXPECT_TRUE(std::filesystem::exists(dir_ / "tiny" / "config.txtpb"));
  const CheckpointMeta meta = ReadCheckpointMeta((dir_ / "tiny" / kCheckpointFile).string());
  EXPECT_EQ(meta.counters.episodes, 4);
  EXPECT_EQ(meta.config.learner().architecture(), pb::REL_TRANSFORMER);
  // metadata.json says the same in words, with what the config alone cannot: the precision as
  // resolved, the CPU and the commit.
  const std::string md = ReadFile((dir_ / "tiny" / "metadata.json").string());
  for (const std::string& want :
       {std::string("\"checkpoint\": \"checkpoint.skyckpt\""),
        std::string("\"architecture\": \"rel-transformer\""),
        std::string("\"algorithm\": \"sac_twin_q\""), std::string("\"networks\": \"clean\""),
        std::string("\"profile\": \"paper\""),
        std::string("\"observation\": \"rel_tokens (8 values)\""), std::string("\"episodes\": 4,"),
        fmt::format("\"updates\": {},", t.counters().updates), std::string("\"precision\": \""),
        std::string("\"cpu\": \""), std::string("\"skysep_commit\": \""),
        std::string("\"config_fnv1a64\": \"")}) {
    EXPECT_NE(md.find(want), std::string::npos) << want << "\n" << md;
  }
  EXPECT_EQ(md.find("\"precision\": \"auto"), std::string::npos) << md;  // resolved, never auto
  // actor.skyckpt: the actor alone, which evaluation loads and a resume refuses.
  const std::string actor_file = (dir_ / "tiny" / learner::kActorFile).string();
  ASSERT_TRUE(std::filesystem::exists(actor_file));
  EXPECT_LT(std::filesystem::file_size(actor_file),
            std::filesystem::file_size(dir_ / "tiny" / kCheckpointFile) / 2);
  const sim::EnvParams params = sim::ResolveEnvParams(c.env());
  learner::LoadedActor full =
      learner::LoadActorFor((dir_ / "tiny" / kCheckpointFile).string(), params);
  learner::LoadedActor alone = learner::LoadActorFor(actor_file, params);
  EXPECT_EQ(alone.meta.counters.episodes, 4);
  const auto p = full.actor->parameters(), q = alone.actor->parameters();
  ASSERT_EQ(p.size(), q.size());
  for (size_t k = 0; k < p.size(); ++k) EXPECT_TRUE(torch::equal(p[k], q[k])) << k;
  try {
    learner::Sac sac(c.learner(), full.featurizer->Spec(c.learner()));
    learner::LoadCheckpointModel(actor_file, &sac);
    FAIL() << "a run resumed from the actor alone";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("holds the actor alone"), std::string::npos) << e.what();
  }
}

// Everything but the wall-clock column.
std::string StripWall(const std::string& csv) {
  std::string out;
  std::stringstream ss(csv);
  std::string line;
  while (std::getline(ss, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

TEST_F(TrainerTest, SameSeedGivesTheSameRun) {
  for (pb::Precision p : {pb::FP32, pb::BF16}) {
    pb::Config a = TinyConfig(dir_.string(), pb::REL_FNN);
    a.mutable_learner()->set_precision(p);
    a.mutable_run()->set_run_id("same" + std::to_string(p));
    pb::Config b = a;
    b.mutable_run()->set_run_id("same" + std::to_string(p) + "b");
    InprocTrainer(a, (dir_ / a.run().run_id()).string(), false).Run(nullptr);
    InprocTrainer(b, (dir_ / b.run().run_id()).string(), false).Run(nullptr);
    EXPECT_EQ(StripWall(Csv(a.run().run_id())), StripWall(Csv(b.run().run_id()))) << p;
  }
}

TEST_F(TrainerTest, ResumeMayChangePrecision) {
  pb::Config c = TinyConfig(dir_.string(), pb::REL_TRANSFORMER);
  c.mutable_run()->set_episodes(2);
  c.mutable_learner()->set_precision(pb::FP32);
  const std::string run = (dir_ / "tiny").string();
  InprocTrainer(c, run, false).Run(nullptr);
  c.mutable_run()->set_episodes(4);
  c.mutable_learner()->set_precision(pb::BF16);
  {
    // One trainer of a run at a time (it holds the run's lock while it lives).
    InprocTrainer resumed(c, run, true);
    EXPECT_TRUE(resumed.sac().precision().bf16);
    resumed.Run(nullptr);
    EXPECT_EQ(resumed.counters().episodes, 4);
    for (const auto& p : resumed.sac().actor()->parameters())
      EXPECT_EQ(p.scalar_type(), torch::kFloat);
  }
  // And back to fp32 from the bf16 run's checkpoint.
  c.mutable_run()->set_episodes(6);  // two envs: episodes end in pairs
  c.mutable_learner()->set_precision(pb::FP32);
  InprocTrainer back(c, run, true);
  EXPECT_FALSE(back.sac().precision().bf16);
  back.Run(nullptr);
  EXPECT_EQ(Lines(Csv("tiny")), 7);
}

TEST_F(TrainerTest, ResumeContinuesCountersAndNetworks) {
  pb::Config c = TinyConfig(dir_.string(), pb::REL_FNN);
  c.mutable_run()->set_episodes(2);
  const std::string run = (dir_ / "tiny").string();
  int64_t updates = 0;
  {
    InprocTrainer t(c, run, false);
    t.Run(nullptr);
    updates = t.counters().updates;
  }
  c.mutable_run()->set_episodes(4);
  InprocTrainer resumed(c, run, true);
  EXPECT_EQ(resumed.counters().episodes, 2);
  EXPECT_EQ(resumed.sac().updates(), updates);
  resumed.Run(nullptr);
  EXPECT_EQ(resumed.counters().episodes, 4);
  EXPECT_EQ(Lines(Csv("tiny")), 5);
}

TEST_F(TrainerTest, ResumedRunEqualsTheUninterruptedOne) {
  // Stopped after 2 of 4 episodes and resumed (with the saved replay table), the run must log
  // exactly what the run trained in one go logs.
  pb::Config c = TinyConfig(dir_.string(), pb::REL_FNN);
  InprocTrainer(c, (dir_ / "tiny").string(), false).Run(nullptr);
  pb::Config half = c;
  half.mutable_run()->set_run_id("tiny2");
  half.mutable_run()->set_episodes(2);
  const std::string run = (dir_ / "tiny2").string();
  InprocTrainer(half, run, false).Run(nullptr);
  ASSERT_TRUE(std::filesystem::exists(run + "/" + replay::kTableFile));
  pb::Config rest = c;
  rest.mutable_run()->set_run_id("tiny2");
  InprocTrainer(rest, run, true).Run(nullptr);
  EXPECT_EQ(StripWall(Csv("tiny2")), StripWall(Csv("tiny")));
  // events.csv: the resume, and no refill (the table was restored).
  const auto restored = learner::ReadRunEvents(run);
  ASSERT_EQ(restored.size(), 1u);
  EXPECT_EQ(restored[0].event, "resume");
  EXPECT_EQ(restored[0].episode, half.run().episodes());

  // Without the table the resumed run refills it and differs (the test can tell).
  InprocTrainer(half, (dir_ / "tiny3").string(), false).Run(nullptr);
  std::filesystem::remove(dir_ / "tiny3" / replay::kTableFile);
  pb::Config rest3 = c;
  rest3.mutable_run()->set_run_id("tiny3");
  InprocTrainer(rest3, (dir_ / "tiny3").string(), true).Run(nullptr);
  EXPECT_NE(StripWall(Csv("tiny3")), StripWall(Csv("tiny")));
  const auto refilled = learner::ReadRunEvents((dir_ / "tiny3").string());
  ASSERT_EQ(refilled.size(), 2u);
  EXPECT_EQ(refilled[0].event, "resume");
  EXPECT_EQ(refilled[1].event, "refill");
  EXPECT_EQ(refilled[1].episode, half.run().episodes());
  EXPECT_NE(refilled[1].detail.find("waits for"), std::string::npos) << refilled[1].detail;
}

TEST_F(TrainerTest, AReplayTableOlderThanTheCheckpointIsRefusedUnlessAccepted) {
  // The replay process's policy (replay::PrepareTable), in process too.
  pb::Config c = TinyConfig(dir_.string(), pb::REL_FNN);
  pb::Config half = c;
  half.mutable_run()->set_episodes(2);
  const std::string run = (dir_ / "tiny").string();
  InprocTrainer(half, run, false).Run(nullptr);
  const auto table = std::filesystem::path(run) / replay::kTableFile;
  const auto ckpt = std::filesystem::path(run) / kCheckpointFile;
  std::filesystem::last_write_time(table,
                                   std::filesystem::last_write_time(ckpt) - std::chrono::hours(1));
  const auto events_before = learner::ReadRunEvents(run).size();
  try {
    InprocTrainer t(c, run, true);
    FAIL() << "an older table was taken silently";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("--accept-older-table"), std::string::npos) << e.what();
  }
  EXPECT_EQ(learner::ReadRunEvents(run).size(), events_before) << "a refused resume wrote events";
  InprocTrainer accepted(c, run, true, /*accept_older_table=*/true);
  accepted.Run(nullptr);
  EXPECT_EQ(accepted.counters().episodes, 4);
}

// The table-start policy the replay process and this trainer share (table_start.h), on a real
// run's checkpoint and table.
TEST_F(TrainerTest, TheTableStartRestoresRefillsOrDoesNothing) {
  pb::Config half = TinyConfig(dir_.string(), pb::REL_FNN);
  half.mutable_run()->set_episodes(2);
  const std::string run = (dir_ / "tiny").string();
  InprocTrainer(half, run, false).Run(nullptr);
  const RunPaths paths = RunPathsIn(run);
  const auto service = [&] {
    return std::make_unique<replay::ReplayService>(half.replay(), PlanRun(half, run).limits.record,
                                                   1, /*samples_per_insert=*/0);
  };
  const auto events = learner::ReadRunEvents(run).size();
  // A fresh start takes nothing, even with a table there.
  auto fresh = service();
  const TableStart none = StartTable(fresh.get(), paths, /*resume=*/false, false);
  EXPECT_EQ(none.restored, 0);
  EXPECT_FALSE(none.refills);
  EXPECT_EQ(fresh->Transitions(), 0);
  // A resume restores the table the run saved.
  auto resumed = service();
  const TableStart restored = StartTable(resumed.get(), paths, true, false);
  EXPECT_EQ(restored.restored, 2 * 20 * 6) << "2 episodes of 20 steps of 6 aircraft";
  EXPECT_FALSE(restored.refills);
  RecordTableStart(restored, paths, 60);
  EXPECT_EQ(learner::ReadRunEvents(run).size(), events) << "a restored table is no event";
  // Without it the resume refills: one "refill" row at the checkpoint's episode.
  std::filesystem::remove(paths.table);
  auto empty = service();
  const TableStart refill = StartTable(empty.get(), paths, true, false);
  EXPECT_TRUE(refill.refills);
  EXPECT_EQ(refill.checkpoint_episodes, 2);
  EXPECT_EQ(learner::ReadRunEvents(run).size(), events) << "StartTable writes nothing";
  RecordTableStart(refill, paths, 60);
  const auto after = learner::ReadRunEvents(run);
  ASSERT_EQ(after.size(), events + 1);
  EXPECT_EQ(after.back().event, "refill");
  EXPECT_EQ(after.back().episode, 2);
  EXPECT_NE(after.back().detail.find("waits for 60 transitions"), std::string::npos);
}

TEST_F(TrainerTest, CorruptOrMismatchedCheckpointIsRefused) {
  pb::Config c = TinyConfig(dir_.string(), pb::REL_FNN);
  c.mutable_run()->set_episodes(2);
  const std::string run = (dir_ / "tiny").string();
  InprocTrainer(c, run, false).Run(nullptr);
  const std::string path = run + "/" + kCheckpointFile;

  pb::Config other = c;
  other.mutable_learner()->set_architecture(pb::ABS_FNN);
  try {
    InprocTrainer t(other, run, true);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("trained with rel-fnn"), std::string::npos) << e.what();
  }

  std::string bytes = ReadFile(path);
  bytes[bytes.size() / 3] ^= 0x01;
  WriteFileAtomic(path, bytes);
  try {
    InprocTrainer t(c, run, true);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kCorrupt);
    EXPECT_NE(std::string(e.what()).find("checksum mismatch"), std::string::npos);
  }
  WriteFileAtomic(path, bytes.substr(0, 100));
  EXPECT_THROW(InprocTrainer(c, run, true), Error);
  std::filesystem::remove(path);
  try {
    InprocTrainer t(c, run, true);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
  }
}

}  // namespace
}  // namespace skysep::runtime
