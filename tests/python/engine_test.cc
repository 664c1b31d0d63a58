#include "python/engine.h"

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "common/config.h"
#include "common/error.h"
#include "python/policies.h"

namespace skysep::python {
namespace {

pb::Config Small(int aircraft) {
  pb::Config c = DefaultConfig();
  c.mutable_env()->set_num_aircraft(aircraft);
  c.mutable_env()->set_episode_steps(5);
  return c;
}

TEST(WorkerPoolTest, RunsEveryIndexOnceOnEveryThreadCount) {
  for (int threads : {1, 2, 4}) {
    WorkerPool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (int n : {0, 1, 7, 100}) {
      std::vector<std::atomic<int>> hits(static_cast<size_t>(n));
      pool.For(n, [&](int i) { ++hits[static_cast<size_t>(i)]; });
      for (int i = 0; i < n; ++i)
        EXPECT_EQ(hits[static_cast<size_t>(i)].load(), 1) << threads << " " << i;
    }
  }
}

TEST(WorkerPoolTest, RethrowsAnExceptionAndStaysUsable) {
  WorkerPool pool(3);
  std::atomic<int> ran{0};
  EXPECT_THROW(pool.For(50,
                        [&](int i) {
                          ++ran;
                          if (i == 17) throw Error(ErrorCode::kInvalidArgument, "index 17");
                        }),
               Error);
  EXPECT_EQ(ran.load(), 50);  // the other indices still ran
  int sum = 0;
  pool.For(1, [&](int i) { sum += i + 1; });
  EXPECT_EQ(sum, 1);
}

TEST(VectorEngineTest, ANonFiniteActionStepsNothing) {
  VectorEngine engine(Small(3), Observation::kRelFnn, 2, 2);
  engine.ResetAll();
  std::vector<double> actions(2 * 3 * 2, 0.1);
  actions[2 * 3 * 2 - 1] = std::nan("");
  std::vector<float> rewards(6);
  StepArrays out;
  out.rewards = rewards.data();
  EXPECT_THROW(engine.Step(actions.data(), out), Error);
  EXPECT_EQ(engine.step_index(0), 0);
  EXPECT_EQ(engine.step_index(1), 0);
  actions.back() = 0.1;
  engine.Step(actions.data(), out);
  EXPECT_EQ(engine.step_index(1), 1);
}

TEST(VectorEngineTest, StepsPastTheEpisodeEndAreRefused) {
  VectorEngine engine(Small(2), Observation::kAbsFnn, 1, 1);
  std::vector<double> actions(4, 0.0);
  StepArrays out;
  EXPECT_THROW(engine.Step(actions.data(), out), Error);  // before any reset
  engine.ResetAll();
  for (int t = 0; t < 5; ++t) engine.Step(actions.data(), out);
  EXPECT_TRUE(engine.done(0));
  EXPECT_THROW(engine.Step(actions.data(), out), Error);
}

TEST(VectorEngineTest, BadSizesNameTheField) {
  try {
    VectorEngine engine(Small(2), Observation::kRelFnn, 0, 1);
    FAIL() << "num_envs 0 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("num_envs = 0: must be in [1, 65536]"), std::string::npos)
        << e.what();
  }
}

TEST(ReferenceBatchPolicyTest, FillsOnlyTheActiveSlots) {
  pb::Config c = Small(6);
  c.mutable_env()->set_num_aircraft_min(2);
  c.mutable_env()->set_num_aircraft_max(6);
  VectorEngine engine(c, Observation::kRelFnn, 8, 1);
  engine.Seed(3);
  engine.ResetAll();
  ReferenceBatchPolicy random("random", 1);
  std::vector<double> actions(8 * 6 * 2, 99.0);
  random.Act(engine, actions.data());
  for (int e = 0; e < 8; ++e) {
    for (int i = 0; i < 6; ++i) {
      for (int k = 0; k < 2; ++k) {
        const double a = actions[static_cast<size_t>((e * 6 + i) * 2 + k)];
        if (i >= engine.num_aircraft(e)) {
          EXPECT_EQ(a, 0.0);
        } else {
          EXPECT_LE(std::abs(a), 1.0);
        }
      }
    }
  }
  EXPECT_THROW(ReferenceBatchPolicy("mvp:0", 0), Error);
  EXPECT_THROW(ReferenceBatchPolicy("ppo", 0), Error);
}

}  // namespace
}  // namespace skysep::python
