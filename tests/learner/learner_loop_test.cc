// The learner loop and its runner at their seams: a fake batch source and fake topics, no DDS,
// no subprocess.
#include "learner/learner_loop.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include <gtest/gtest.h>

#include "common/config.h"
#include "common/error.h"
#include "common/sim/params.h"
#include "common/tfevents.h"
#include "common/nets/featurize.h"
#include "common/nets/weights.h"
#include "common/torch_runtime.h"
#include "learner/checkpoint.h"
#include "learner/episode_log.h"
#include "learner/learner_runner.h"
#include "replay/service.h"
#include "tests/testing/episodes.h"
#include "tests/testing/fakes.h"

namespace skysep::learner {
namespace {

using namespace std::chrono_literals;
using testing::FakeBatchSource;
using testing::QueueSubscriber;
using testing::RecordingPublisher;

pb::Config SmallConfig(const std::string& dir) {
  pb::Config c = DefaultConfig();
  c.mutable_run()->set_out_dir(dir);
  c.mutable_run()->set_run_id("loop");
  c.mutable_run()->set_episodes(3);
  c.mutable_env()->set_num_aircraft(4);
  c.mutable_env()->set_episode_steps(10);
  c.mutable_learner()->set_architecture(pb::REL_FNN);
  c.mutable_learner()->set_hidden(16);
  c.mutable_learner()->set_batch_mode(pb::AGENT_ROWS);
  c.mutable_learner()->set_batch_size(16);
  c.mutable_learner()->set_publish_every_updates(3);
  c.mutable_learner()->set_checkpoint_every_updates(4);
  return c;
}

class LearnerLoopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SetTorchThreads(1);
    dir_ = std::filesystem::temp_directory_path() /
           ("skysep_loop_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    config_ = SmallConfig(dir_.string());
    pb::ReplayConfig rc;
    rc.set_capacity_transitions(10000);
    rc.set_min_size_transitions(1);
    service_ = std::make_unique<replay::ReplayService>(rc, wire::RunLimitsFor(config_).record, 3,
                                                       rc.samples_per_insert());
    service_->InsertNow(testing::EpisodeBatch(0, 0));
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string RunDir() const { return (dir_ / "loop").string(); }
  std::optional<pb::SampledBatch> Sample() {
    return service_->Sample(pb::AGENT_ROWS, config_.learner().batch_size(), 0ms);
  }

  std::filesystem::path dir_;
  pb::Config config_;
  std::unique_ptr<replay::ReplayService> service_;
};

pb::EpisodeReport Report(uint64_t episode) {
  pb::EpisodeReport r;
  r.set_episode(episode);
  r.set_reward(-1.5);
  r.set_intrusions(2);
  r.set_drift_deg(3);
  return r;
}

TEST_F(LearnerLoopTest, PublishesWeightsEveryKUpdates) {
  FakeBatchSource source([&] { return Sample(); });
  RecordingPublisher<pb::Weights> weights;
  LearnerLoop loop(config_, RunDir(), false, &source, &weights);
  for (int k = 0; k < 7; ++k) ASSERT_EQ(loop.Step(0ms), LearnerLoop::StepResult::kUpdated);
  ASSERT_EQ(weights.messages.size(), 2u);
  EXPECT_EQ(weights.messages[0].version(), 3u);
  EXPECT_EQ(weights.messages[1].version(), 6u);
  // The blob is the learner's actor: it loads into an actor of the same networks.
  const sim::EnvParams params = sim::ResolveEnvParams(config_.env());
  const sim::Normalizer norm = sim::LoadNormalizer(config_.env(), params);
  nets::Actor a(nets::Featurizer(pb::REL_FNN, params, norm).Spec(16));
  EXPECT_NO_THROW(nets::ImportActorWeights(weights.messages[1].blob(), &a));
}

TEST_F(LearnerLoopTest, NoBatchNoUpdate) {
  FakeBatchSource source([] { return std::nullopt; });
  RecordingPublisher<pb::Weights> weights;
  LearnerLoop loop(config_, RunDir(), false, &source, &weights);
  EXPECT_EQ(loop.Step(0ms), LearnerLoop::StepResult::kWaiting);
  EXPECT_EQ(loop.updates(), 0);
  EXPECT_EQ(source.calls, 1);
}

TEST_F(LearnerLoopTest, CheckpointsEveryNUpdatesUnlessTheCallerDoes) {
  FakeBatchSource source([&] { return Sample(); });
  RecordingPublisher<pb::Weights> weights;
  const std::string ckpt = RunDir() + "/" + kCheckpointFile;
  {
    LearnerLoop loop(config_, RunDir(), false, &source, &weights);
    for (int k = 0; k < 3; ++k) loop.Step(0ms);
    EXPECT_FALSE(std::filesystem::exists(ckpt));
    loop.Step(0ms);
    ASSERT_TRUE(std::filesystem::exists(ckpt));
    EXPECT_EQ(ReadCheckpointMeta(ckpt).counters.updates, 4);
  }
  std::filesystem::remove_all(RunDir());
  LearnerOptions options;
  options.periodic_checkpoints = false;
  options.checkpoint_extras = [](CheckpointMeta* m) { m->counters.env_steps = 1234; };
  LearnerLoop loop(config_, RunDir(), false, &source, &weights, options);
  for (int k = 0; k < 5; ++k) loop.Step(0ms);
  EXPECT_FALSE(std::filesystem::exists(ckpt));
  loop.Checkpoint();
  const CheckpointMeta meta = ReadCheckpointMeta(ckpt);
  EXPECT_EQ(meta.counters.updates, 5);
  EXPECT_EQ(meta.counters.env_steps, 1234);
}

// metadata.json beside a checkpoint that names other networks: the files are of different runs,
// and reading the checkpoint (resume, eval, the Python package) refuses naming the field.
TEST_F(LearnerLoopTest, AStrayMetadataFileIsRefusedNamingTheField) {
  FakeBatchSource source([&] { return Sample(); });
  RecordingPublisher<pb::Weights> weights;
  LearnerLoop loop(config_, RunDir(), false, &source, &weights);
  loop.Step(0ms);
  loop.Checkpoint();
  const std::string ckpt = RunDir() + "/" + kCheckpointFile;
  const std::string md = RunDir() + "/" + kMetadataFile;
  EXPECT_NO_THROW(ReadCheckpointMeta(ckpt));
  std::string text;
  {
    std::ifstream in(md);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const size_t at = text.find("\"architecture\": \"rel-fnn\"");
  ASSERT_NE(at, std::string::npos) << text;
  text.replace(at, std::string("\"architecture\": \"rel-fnn\"").size(),
               "\"architecture\": \"rel-transformer\"");
  std::ofstream(md, std::ios::trunc) << text;
  for (const std::string& file : {ckpt, RunDir() + "/" + kActorFile}) {
    try {
      (void)ReadCheckpointMeta(file);
      ADD_FAILURE() << file << " was read beside a metadata.json of other networks";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kCorrupt);
      EXPECT_NE(std::string(e.what()).find("says architecture = rel-transformer, but"),
                std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find("holds architecture = rel-fnn"), std::string::npos)
          << e.what();
    }
  }
}

// run.tensorboard (the default): the loop writes episode scalars as episodes are logged and
// update scalars every run.tensorboard_every_updates updates.
TEST_F(LearnerLoopTest, WritesTensorboardScalars) {
  config_.mutable_run()->set_tensorboard_every_updates(2);
  FakeBatchSource source([&] { return Sample(); });
  RecordingPublisher<pb::Weights> weights;
  {
    LearnerLoop loop(config_, RunDir(), false, &source, &weights);
    for (int k = 0; k < 5; ++k) loop.Step(0ms);
    loop.OnEpisode(Report(0));
    loop.OnEpisode(Report(1));
  }
  const auto files = tfevents::ListEventFiles(RunDir() + "/" + kTensorboardDir);
  ASSERT_EQ(files.size(), 1u);
  std::map<std::string, std::vector<int64_t>> steps;
  for (const auto& sc : tfevents::ReadEventFile(files[0]).scalars) steps[sc.tag].push_back(sc.step);
  EXPECT_EQ(steps["train/critic_loss"], (std::vector<int64_t>{2, 4}));
  EXPECT_EQ(steps["rollout/ep_rew_mean"], (std::vector<int64_t>{1, 2}));
  // Switched off, no directory.
  std::filesystem::remove_all(RunDir());
  config_.mutable_run()->set_tensorboard(false);
  LearnerLoop off(config_, RunDir(), false, &source, &weights);
  off.Step(0ms);
  EXPECT_FALSE(std::filesystem::exists(RunDir() + "/" + kTensorboardDir));
}

// run.keep_actor_every_episodes = K: the first checkpoint past each multiple of K keeps the
// actor as actors/actor-ep<episodes>.skyckpt, a loadable copy of that checkpoint's actor; a
// resume keeps counting from the checkpoint's episodes.
TEST_F(LearnerLoopTest, KeepsTheActorEveryKEpisodes) {
  config_.mutable_run()->set_keep_actor_every_episodes(3);
  config_.mutable_run()->set_episodes(100);
  FakeBatchSource source([&] { return Sample(); });
  RecordingPublisher<pb::Weights> weights;
  const auto kept = [&] {
    std::vector<std::string> names;
    if (!std::filesystem::exists(RunDir() + "/actors")) return names;
    for (const auto& e : std::filesystem::directory_iterator(RunDir() + "/actors"))
      names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  };
  {
    LearnerLoop loop(config_, RunDir(), false, &source, &weights);
    for (int e = 0; e < 2; ++e) loop.OnEpisode(Report(e));
    loop.Step(0ms);
    loop.Checkpoint();
    EXPECT_TRUE(kept().empty());
    for (int e = 2; e < 4; ++e) loop.OnEpisode(Report(e));  // 4 episodes: past 3
    loop.Checkpoint();
    loop.OnEpisode(Report(4));  // 5: the same multiple, nothing new
    loop.Checkpoint();
    EXPECT_EQ(kept(), (std::vector<std::string>{"actor-ep000004.skyckpt"}));
    EXPECT_EQ(ReadFile(RunDir() + "/actors/actor-ep000004.skyckpt").size(),
              ReadFile(RunDir() + "/" + kActorFile).size());
  }
  {
    LearnerLoop resumed(config_, RunDir(), true, &source, &weights);
    resumed.Checkpoint();  // 5 episodes, as checkpointed: nothing new
    EXPECT_EQ(kept().size(), 1u);
    resumed.OnEpisode(Report(5));  // 6: the second multiple
    resumed.Step(0ms);
    resumed.Checkpoint();
  }
  EXPECT_EQ(kept(), (std::vector<std::string>{"actor-ep000004.skyckpt", "actor-ep000006.skyckpt"}));
  const std::string six = RunDir() + "/actors/actor-ep000006.skyckpt";
  EXPECT_EQ(ReadCheckpointMeta(six).counters.episodes, 6);
  const LoadedActor loaded = LoadActorFor(six, sim::ResolveEnvParams(config_.env()));
  EXPECT_TRUE(loaded.actor);
}

// One trainer per run directory: a second learner on it (another trainer, or a --resume of the
// running run) is refused before it writes anything; once the first is gone the run is free.
TEST_F(LearnerLoopTest, ASecondTrainerOnTheRunIsRefused) {
  FakeBatchSource source([&] { return Sample(); });
  RecordingPublisher<pb::Weights> weights;
  {
    LearnerLoop first(config_, RunDir(), false, &source, &weights);
    first.Step(0ms);
    first.Checkpoint();
    const auto csv_size = std::filesystem::file_size(RunDir() + "/episodes.csv");
    try {
      LearnerLoop second(config_, RunDir(), true, &source, &weights);
      ADD_FAILURE() << "a second learner took the run";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
      EXPECT_NE(std::string(e.what()).find("is in use by another skysep trainer (pid " +
                                           std::to_string(::getpid())),
                std::string::npos)
          << e.what();
    }
    EXPECT_EQ(std::filesystem::file_size(RunDir() + "/episodes.csv"), csv_size);
  }
  EXPECT_NO_THROW(LearnerLoop(config_, RunDir(), true, &source, &weights));
}

TEST_F(LearnerLoopTest, EpisodesAreLoggedUpToTheRunsLength) {
  FakeBatchSource source([&] { return Sample(); });
  RecordingPublisher<pb::Weights> weights;
  LearnerLoop loop(config_, RunDir(), false, &source, &weights);
  for (uint64_t e = 0; e < 5; ++e) loop.OnEpisode(Report(e));
  EXPECT_TRUE(loop.done());
  EXPECT_EQ(loop.episodes(), 3);
  std::ifstream in(RunDir() + "/episodes.csv");
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("episode,actor,env,policy_version,updates,reward,", 0), 0u) << header;
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 3);
}

TEST_F(LearnerLoopTest, RunnerStopsOnTheControlTopicWithACheckpoint) {
  FakeBatchSource source([&] { return Sample(); });
  RecordingPublisher<pb::Weights> weights;
  QueueSubscriber<pb::EpisodeReport> episodes;
  QueueSubscriber<pb::RunControl> control;
  RecordingPublisher<pb::LearnerStatus> status;
  std::atomic<bool> stop{false};
  LearnerLoop loop(config_, RunDir(), false, &source, &weights);
  LearnerRunner runner(config_, &loop, {&episodes, &control, &status}, &stop);
  pb::RunControl m;
  m.set_stop(true);
  control.Push(m, "learner");
  EXPECT_EQ(runner.Run(), LearnerRunner::Outcome::kToldToStop);
  EXPECT_EQ(weights.messages.size(), 1u) << "the first weights go out before any update";
  EXPECT_TRUE(std::filesystem::exists(RunDir() + "/" + kCheckpointFile));
  ASSERT_FALSE(status.messages.empty());
}

TEST_F(LearnerLoopTest, RunnerTrainsUntilTheRunsEpisodesAreLogged) {
  FakeBatchSource source([&] { return Sample(); });
  RecordingPublisher<pb::Weights> weights;
  QueueSubscriber<pb::EpisodeReport> episodes;
  QueueSubscriber<pb::RunControl> control;
  RecordingPublisher<pb::LearnerStatus> status;
  std::atomic<bool> stop{false};
  LearnerLoop loop(config_, RunDir(), false, &source, &weights);
  RecordingPublisher<pb::RunControl> stop_out;
  LearnerTopics topics{&episodes, &control, &status};
  topics.stop_out = &stop_out;
  LearnerRunner runner(config_, &loop, topics, &stop);
  for (uint64_t e = 0; e < 3; ++e) episodes.Push(Report(e), "actor-0");
  EXPECT_EQ(runner.Run(), LearnerRunner::Outcome::kDone);
  EXPECT_EQ(loop.episodes(), 3);
  EXPECT_EQ(loop.updates(), 1) << "one update, then the reports end the run";
  EXPECT_EQ(status.messages.back().episodes(), 3);
  ASSERT_EQ(stop_out.messages.size(), 1u) << "the run ends by telling every process to stop";
  EXPECT_TRUE(stop_out.messages[0].stop());
}

TEST_F(LearnerLoopTest, RunnerCountsTheReportsAnActorsEpisodeNumbersSkip) {
  config_.mutable_run()->set_episodes(100);
  FakeBatchSource source([&] { return Sample(); });
  RecordingPublisher<pb::Weights> weights;
  QueueSubscriber<pb::EpisodeReport> episodes;
  QueueSubscriber<pb::RunControl> control;
  RecordingPublisher<pb::LearnerStatus> status;
  std::atomic<bool> stop{false};
  LearnerLoop loop(config_, RunDir(), false, &source, &weights);
  LearnerRunner runner(config_, &loop, {&episodes, &control, &status}, &stop);
  const auto report = [](uint32_t env, uint64_t episode) {
    pb::EpisodeReport r = Report(episode);
    r.set_env_id(env);
    return r;
  };
  // env 0: 0, 1, 4 (2 and 3 lost), then 0 (the actor started again: no loss); env 1: 5, 6 (an
  // actor resumed at 5: its first is no gap); actor-1 env 0: 0, 2 (1 lost).
  episodes.Push(report(0, 0), "actor-0");
  episodes.Push(report(0, 1), "actor-0");
  episodes.Push(report(1, 5), "actor-0");
  runner.TakeEpisodes(0ms);
  EXPECT_EQ(runner.lost_reports(), 0);
  EXPECT_TRUE(ReadRunEvents(RunDir()).empty());
  episodes.Push(report(0, 4), "actor-0");
  episodes.Push(report(1, 6), "actor-0");
  episodes.Push(report(0, 0), "actor-1");
  episodes.Push(report(0, 2), "actor-1");
  runner.TakeEpisodes(0ms);
  EXPECT_EQ(runner.lost_reports(), 3);
  episodes.Push(report(0, 0), "actor-0");
  episodes.Push(report(0, 1), "actor-0");
  runner.TakeEpisodes(0ms);
  EXPECT_EQ(runner.lost_reports(), 3) << "a new start of actor-0 is no loss";
  EXPECT_EQ(loop.episodes(), 9) << "what arrived is logged; what was lost is counted";
  const auto events = ReadRunEvents(RunDir());
  ASSERT_EQ(events.size(), 2u) << "one row per actor that lost reports";
  EXPECT_EQ(events[0].event, "lost-reports");
  EXPECT_NE(
      events[0].detail.find("actor-0 env 0 reported episode 4 after 1: 2 episode report(s) lost"),
      std::string::npos)
      << events[0].detail;
  EXPECT_NE(events[1].detail.find("actor-1 env 0"), std::string::npos) << events[1].detail;
}

}  // namespace
}  // namespace skysep::learner
