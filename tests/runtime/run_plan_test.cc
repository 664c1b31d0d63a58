// The run plan: what every process derives from a config, derived once.
#include "runtime/run_plan.h"

#include <utility>

#include <gtest/gtest.h>

#include "common/config.h"
#include "learner/checkpoint_meta.h"
#include "replay/replay_config.h"
#include "replay/service.h"
#include "replay/table_file.h"
#include "tests/testing/episodes.h"

namespace skysep::runtime {
namespace {

using namespace std::chrono_literals;

TEST(RunPlanTest, PathsAreTheRunsFilesInItsDirectory) {
  pb::Config c = DefaultConfig();
  c.mutable_run()->set_out_dir("/tmp/out");
  c.mutable_run()->set_run_id("r1");
  const RunPlan plan = PlanRun(c);
  EXPECT_EQ(plan.paths.dir, "/tmp/out/r1");
  EXPECT_EQ(plan.paths.checkpoint, std::string("/tmp/out/r1/") + learner::kCheckpointFile);
  EXPECT_EQ(plan.paths.table, std::string("/tmp/out/r1/") + replay::kTableFile);
  EXPECT_EQ(plan.paths.ledgers, "/tmp/out/r1/ledgers");
  EXPECT_EQ(PlanRun(c, "/elsewhere").paths.table, std::string("/elsewhere/") + replay::kTableFile);
  EXPECT_EQ(RunPathsOf(c).checkpoint, plan.paths.checkpoint);
  EXPECT_EQ(RunPathsOf(c).File("config.txtpb"), "/tmp/out/r1/config.txtpb");
}

TEST(RunPlanTest, DerivedValuesFollowTheConfig) {
  pb::Config c = DefaultConfig();
  c.mutable_env()->set_num_aircraft(30);
  c.mutable_actor()->set_num_envs(3);
  c.mutable_learner()->set_batch_size(512);
  const RunPlan plan = PlanRun(c);
  EXPECT_EQ(plan.env.num_aircraft, 30);
  EXPECT_EQ(plan.step_transitions, 90);
  EXPECT_EQ(plan.limits.record.num_aircraft, 30);
  EXPECT_EQ(plan.limits.max_batch_size, 512);
  EXPECT_EQ(plan.limits.num_envs, 3);
  EXPECT_DOUBLE_EQ(plan.samples_per_insert, replay::EffectiveSamplesPerInsert(c));
}

// The participant's sample limit holds the run's largest message: a batch of learner.batch_size
// whole joint steps (both states of every aircraft), as the replay samples and serialises it.
TEST(RunPlanTest, TheSampleLimitHoldsTheLargestSampledBatch) {
  for (const auto& [n, batch] : {std::pair{20, 2048}, std::pair{40, 4096}}) {
    pb::Config c = DefaultConfig();
    c.mutable_env()->set_num_aircraft(n);
    c.mutable_env()->set_episode_steps(10);
    c.mutable_learner()->set_batch_size(batch);
    c.mutable_replay()->set_min_size_transitions(1);
    const RunPlan plan = PlanRun(c);
    replay::ReplayService service(c.replay(), plan.limits.record, 1, /*samples_per_insert=*/0);
    for (uint64_t e = 0; e < 3; ++e) service.InsertNow(testing::EpisodeBatch(0, e, n, 10));
    const auto b = service.Sample(pb::JOINT_STEPS, batch, 1s);
    ASSERT_TRUE(b.has_value()) << n;
    EXPECT_EQ(b->states_size(), batch);
    EXPECT_LE(b->ByteSizeLong(), plan.max_sample_bytes) << n << " aircraft, batch " << batch;
  }
}

}  // namespace
}  // namespace skysep::runtime
