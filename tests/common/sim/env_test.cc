#include "common/sim/env.h"

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/sim/reference_policies.h"
#include "common/sim/scenario.h"
#include "tests/common/sim/sim_test_util.h"

namespace skysep::sim {
namespace {

struct Trace {
  std::vector<double> state;
  std::vector<float> rewards;
  std::vector<EpisodeMetrics> episodes;
};

void Append(std::vector<double>* v, const Eigen::ArrayXd& a) {
  v->insert(v->end(), a.data(), a.data() + a.size());
}

Trace RunTrace(pb::Profile profile, uint64_t env_seed, uint64_t policy_seed, int episodes) {
  const EnvParams p = testing::Params(profile);
  Env env(p, env_seed);
  RandomPolicy policy(policy_seed);
  std::vector<double> actions(40);
  Trace t;
  for (int e = 0; e < episodes; ++e) {
    env.Reset();
    while (!env.done()) {
      policy.Act(env.scene(), env.kinematics(), actions);
      env.Step(actions);
      for (const auto* a :
           {&env.scene().x, &env.scene().y, &env.scene().track, &env.scene().speed}) {
        Append(&t.state, *a);
      }
      t.rewards.insert(t.rewards.end(), env.rewards().begin(), env.rewards().end());
    }
    t.episodes.push_back(env.episode_metrics());
  }
  return t;
}

// A diverged policy's NaN action must not score as a perfect, intrusion-free step.
TEST(EnvTest, ANonFiniteActionIsAnErrorNotAScore) {
  Env env(testing::Params(pb::PAPER), 3);
  env.Reset();
  std::vector<double> actions(2 * static_cast<size_t>(env.scene().num_aircraft()), 0.0);
  env.Step(actions);
  actions[5] = std::nan("");
  try {
    env.Step(actions);
    FAIL() << "a NaN action was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kDiverged);
    EXPECT_NE(std::string(e.what()).find("action speed of aircraft 2 at step 1 is nan"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(env.step_index(), 1) << "the failed step changed nothing";
  actions[5] = INFINITY;
  EXPECT_THROW(env.Step(actions), Error);
}

TEST(EnvTest, SameSeedGivesBitIdenticalEpisodes) {
  for (pb::Profile profile : {pb::PAPER, pb::ATCENV}) {
    const Trace a = RunTrace(profile, 42, 7, 2);
    const Trace b = RunTrace(profile, 42, 7, 2);
    ASSERT_EQ(a.state.size(), b.state.size());
    EXPECT_EQ(std::memcmp(a.state.data(), b.state.data(), a.state.size() * sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(a.rewards.data(), b.rewards.data(), a.rewards.size() * sizeof(float)), 0);
    EXPECT_EQ(a.episodes[1].reward, b.episodes[1].reward);
  }
}

TEST(EnvTest, MixedTrafficDrawsEachEpisodesCountFromItsRange) {
  pb::EnvConfig c;
  c.set_num_aircraft_min(3);
  c.set_num_aircraft_max(7);
  FillProfileDefaults(&c);
  EXPECT_EQ(c.num_aircraft(), 7);  // the largest scene
  c.set_episode_steps(2);
  const EnvParams p = ResolveEnvParams(c);
  ASSERT_TRUE(p.mixed_traffic());
  Env a(p, 11), b(p, 11);
  std::vector<int> seen(8, 0);
  for (int e = 0; e < 200; ++e) {
    a.Reset();
    b.Reset();
    const int n = a.num_aircraft();
    ASSERT_EQ(n, b.num_aircraft());  // one seed, one sequence of counts and scenes
    ASSERT_GE(n, 3);
    ASSERT_LE(n, 7);
    ++seen[static_cast<size_t>(n)];
    std::vector<double> actions(static_cast<size_t>(2 * n), 0.0);
    while (!a.done()) a.Step(actions);
    EXPECT_EQ(a.rewards().size(), static_cast<size_t>(n));
    EXPECT_EQ(a.episode_metrics().safety.agent_steps, 2 * n);
  }
  for (int n = 3; n <= 7; ++n) EXPECT_GT(seen[static_cast<size_t>(n)], 20) << n;  // ~40 each

  // Without a range the scenario stream is what it always was (no extra draw).
  pb::EnvConfig fixed;
  fixed.set_num_aircraft(7);
  const EnvParams q = ResolveEnvParams(fixed);
  EXPECT_FALSE(q.mixed_traffic());
  Env f(q, 11);
  f.Reset();
  EXPECT_EQ(f.num_aircraft(), 7);
  Rng rng(11);
  const Scene direct = GenerateScenario(q, &rng);
  EXPECT_EQ(f.scene().x[0], direct.x[0]);
}

TEST(EnvTest, MixedTrafficConfigErrorsNameTheFields) {
  pb::EnvConfig c;
  c.set_num_aircraft_min(3);
  ConfigErrors errors;
  ValidateEnvConfig(c, &errors);
  try {
    errors.ThrowIfAny();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("env.num_aircraft_min = 3: needs its partner"),
              std::string::npos)
        << e.what();
  }
  pb::EnvConfig d;
  d.set_num_aircraft_min(9);
  d.set_num_aircraft_max(4);
  FillProfileDefaults(&d);
  ConfigErrors e2;
  ValidateEnvConfig(d, &e2);
  EXPECT_THROW(e2.ThrowIfAny(), Error);
}

TEST(EnvTest, DifferentEnvIdsGiveDifferentScenarios) {
  const EnvParams p = testing::Params(pb::PAPER);
  Env a(p, EnvSeed(1, 0, 0));
  Env b(p, EnvSeed(1, 0, 1));
  Env c(p, EnvSeed(1, 1, 0));
  a.Reset();
  b.Reset();
  c.Reset();
  EXPECT_NE(a.scene().x[0], b.scene().x[0]);
  EXPECT_NE(a.scene().x[0], c.scene().x[0]);
  EXPECT_NE(b.scene().x[0], c.scene().x[0]);
}

TEST(EnvTest, ScenariosDoNotDependOnThePolicy) {
  const EnvParams p = testing::Params(pb::PAPER);
  Env a(p, 5), b(p, 5);
  NoDriftPolicy straight;
  RandomPolicy random(3);
  std::vector<double> actions(40);
  for (int e = 0; e < 2; ++e) {
    a.Reset();
    b.Reset();
    EXPECT_EQ(a.scene().x[7], b.scene().x[7]);
    while (!a.done()) {
      straight.Act(a.scene(), a.kinematics(), actions);
      a.Step(actions);
      random.Act(b.scene(), b.kinematics(), actions);
      b.Step(actions);
    }
  }
}

TEST(EnvTest, EpisodeLastsEpisodeStepsAndNoDriftKeepsDriftZero) {
  const EnvParams p = testing::Params(pb::PAPER);
  Env env(p, 1);
  env.Reset();
  NoDriftPolicy policy;
  std::vector<double> actions(40);
  int steps = 0;
  while (!env.done()) {
    policy.Act(env.scene(), env.kinematics(), actions);
    env.Step(actions);
    ++steps;
  }
  EXPECT_EQ(steps, 150);
  const EpisodeMetrics m = env.episode_metrics();
  EXPECT_EQ(m.steps, 150);
  EXPECT_NEAR(m.drift_deg, 0.0, 1e-9);
  // With zero drift the reward is the intrusion term only: -intrusions in the paper profile.
  EXPECT_NEAR(m.reward, -m.intrusions, 1e-9);
}

TEST(EnvTest, RandomPolicyDriftsAndIsCentred) {
  RandomPolicy policy(11);
  const Scene s = testing::MakeScene({{0, 0, 0, 200, 0, 1}});
  Kinematics k;
  std::vector<double> a(2);
  double sum = 0, sq = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    policy.Act(s, k, a);
    sum += a[0];
    sq += a[0] * a[0];
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(std::sqrt(sq / n), 0.33, 0.01);
}

}  // namespace
}  // namespace skysep::sim
