// The actor runner at its seam: fake topics, no DDS, no subprocess.
#include "actor/actor_runner.h"

#include <functional>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/config.h"
#include "common/nets/featurize.h"
#include "common/nets/weights.h"
#include "common/sim/normalization.h"
#include "common/sim/reference_policies.h"
#include "common/sim/shield.h"
#include "common/torch_runtime.h"
#include "common/wire_checks.h"
#include "tests/testing/fakes.h"

namespace skysep::actor {
namespace {

using namespace std::chrono_literals;
using testing::QueueSubscriber;
using testing::RecordingPublisher;

pb::Config SmallConfig() {
  pb::Config c = DefaultConfig();
  c.mutable_env()->set_num_aircraft(4);
  c.mutable_env()->set_episode_steps(3);
  c.mutable_actor()->set_num_envs(2);
  c.mutable_learner()->set_architecture(pb::REL_FNN);
  c.mutable_learner()->set_hidden(16);
  return c;
}

// Weights of version `version` for the config's actor network.
pb::Weights WeightsFor(const pb::Config& c, uint64_t version, pb::Architecture arch = pb::REL_FNN) {
  const sim::EnvParams params = sim::ResolveEnvParams(c.env());
  const sim::Normalizer norm = sim::LoadNormalizer(c.env(), params);
  const nets::Featurizer f(arch, params, norm);
  nets::Actor a(f.Spec(c.learner().hidden()));
  pb::Weights w;
  w.set_version(version);
  w.set_blob(nets::ExportActorWeights(a));
  return w;
}

pb::InsertPermit Permit(bool accepting) {
  pb::InsertPermit p;
  p.set_accepting(accepting);
  return p;
}

struct Fixture {
  explicit Fixture(const pb::Config& c, std::function<void()> resync = nullptr)
      : runner(c, 3, Topics(std::move(resync)), &stop) {}
  ActorTopics Topics(std::function<void()> resync) {
    ActorTopics t{&steps, &episodes, &weights, &permit, &control};
    t.resync = std::move(resync);
    return t;
  }
  RecordingPublisher<pb::StepBatch> steps;
  RecordingPublisher<pb::EpisodeReport> episodes;
  QueueSubscriber<pb::Weights> weights;
  QueueSubscriber<pb::InsertPermit> permit;
  QueueSubscriber<pb::RunControl> control;
  std::atomic<bool> stop{false};
  ActorRunner runner;
};

TEST(ActorRunnerTest, StepsOnlyWithWeightsAndAPermit) {
  SetTorchThreads(1);
  const pb::Config c = SmallConfig();
  Fixture f(c);
  f.permit.Push(Permit(true), "replay");
  EXPECT_FALSE(f.runner.Step(0ms)) << "stepped without weights";
  f.weights.Push(WeightsFor(c, 5), "learner");
  f.permit.Push(Permit(false), "replay");
  EXPECT_FALSE(f.runner.Step(0ms)) << "stepped while the replay holds the actors back";
  EXPECT_TRUE(f.steps.messages.empty());
  f.permit.Push(Permit(true), "replay");
  EXPECT_TRUE(f.runner.Step(0ms));
  ASSERT_EQ(f.steps.messages.size(), 1u);
}

TEST(ActorRunnerTest, HoldsWhileAReaderIsUnmatchedAndSendsAgainWhenItIsBack) {
  SetTorchThreads(1);
  const pb::Config c = SmallConfig();
  size_t published_at_resync = 99;
  int resyncs = 0;
  Fixture* fixture = nullptr;
  Fixture f(c, [&] {
    ++resyncs;
    published_at_resync = fixture->steps.messages.size();
  });
  fixture = &f;
  bool replay_matched = true, learner_matched = true;
  f.steps.on_wait = [&] { return replay_matched; };
  f.episodes.on_wait = [&] { return learner_matched; };
  f.permit.Push(Permit(true), "replay");
  f.weights.Push(WeightsFor(c, 5), "learner");
  ASSERT_TRUE(f.runner.Step(0ms));
  replay_matched = false;
  EXPECT_FALSE(f.runner.Step(0ms)) << "stepped with no replay reader";
  replay_matched = true;
  learner_matched = false;
  EXPECT_FALSE(f.runner.Step(0ms)) << "stepped with no episode-report reader";
  EXPECT_EQ(f.steps.messages.size(), 1u);
  EXPECT_EQ(resyncs, 0);
  learner_matched = true;
  ASSERT_TRUE(f.runner.Step(0ms));
  EXPECT_EQ(resyncs, 1) << "readers back: what the replay lacks goes again";
  EXPECT_EQ(published_at_resync, 1u) << "before anything new is sent";
  EXPECT_EQ(f.steps.messages.size(), 2u);
}

// The replay's permit says how far it accepted each actor's step messages; this actor hears
// its own number only, and holds once a step message has waited 5 s for that word.
TEST(ActorRunnerTest, HearsItsOwnAcknowledgementsAndHoldsWhileTheyLag) {
  SetTorchThreads(1);
  const pb::Config c = SmallConfig();
  Fixture f(c);
  std::vector<uint64_t> heard;
  auto waited = std::chrono::steady_clock::duration::zero();
  ActorTopics t = f.Topics(nullptr);
  t.steps_accepted = [&](uint64_t seq) { heard.push_back(seq); };
  t.steps_unacknowledged_for = [&] { return waited; };
  ActorRunner runner(c, 3, t, &f.stop);
  pb::InsertPermit p = Permit(true);
  for (auto [who, seq] : {std::pair{"actor-2", 40}, std::pair{"actor-3", 7}}) {
    pb::SenderSequence* q = p.add_last_step_messages();
    q->set_sender(who);
    q->set_seq(seq);
  }
  f.permit.Push(p, "replay");
  f.weights.Push(WeightsFor(c, 5), "learner");
  ASSERT_TRUE(runner.Step(0ms));
  EXPECT_EQ(heard, std::vector<uint64_t>{7}) << "actor-2's number is not this actor's";
  waited = 6s;
  EXPECT_FALSE(runner.Step(0ms)) << "stepped with a step message unacknowledged for 6 s";
  EXPECT_EQ(f.steps.messages.size(), 1u);
  waited = 1s;
  EXPECT_TRUE(runner.Step(0ms));
  EXPECT_EQ(f.steps.messages.size(), 2u);
}

TEST(ActorRunnerTest, RecordsAreWellFormedAndStampedWithThePolicyVersion) {
  SetTorchThreads(1);
  const pb::Config c = SmallConfig();
  Fixture f(c);
  f.permit.Push(Permit(true), "replay");
  f.weights.Push(WeightsFor(c, 5), "learner");
  ASSERT_TRUE(f.runner.Step(0ms));
  f.weights.Push(WeightsFor(c, 9), "learner");
  for (int k = 0; k < 2; ++k) ASSERT_TRUE(f.runner.Step(0ms));
  ASSERT_EQ(f.steps.messages.size(), 3u);
  const wire::RunLimits limits = wire::RunLimitsFor(c);
  for (size_t m = 0; m < f.steps.messages.size(); ++m) {
    const pb::StepBatch& b = f.steps.messages[m];
    EXPECT_EQ(wire::CheckStepBatch(b, "actor-3", limits), "") << "batch " << m;
    for (const auto& r : b.records()) {
      EXPECT_EQ(wire::CheckStepRecord(r, limits.record), "");
      EXPECT_EQ(r.actor_id(), 3u);
      EXPECT_EQ(r.policy_version(), m == 0 ? 5u : 9u) << "batch " << m;
    }
  }
  // Two envs: one record each per step, plus each env's final state on the episode's last step.
  EXPECT_EQ(f.steps.messages[0].records_size(), 2);
  EXPECT_EQ(f.steps.messages[2].records_size(), 4);
  EXPECT_EQ(f.steps.messages[2].records(1).step_index(), 3);
  EXPECT_EQ(f.steps.messages[2].records(1).action_size(), 0);
  ASSERT_EQ(f.episodes.messages.size(), 2u);
  EXPECT_EQ(f.episodes.messages[0].policy_version(), 9u);
  EXPECT_EQ(f.runner.loop().records_published(), 2 + 2 + 4);
}

TEST(ActorRunnerTest, RejectedWeightsLeaveTheOnesInUse) {
  SetTorchThreads(1);
  const pb::Config c = SmallConfig();
  Fixture f(c);
  f.permit.Push(Permit(true), "replay");
  f.weights.Push(WeightsFor(c, 5), "learner");
  ASSERT_TRUE(f.runner.Step(0ms));
  f.weights.Push(WeightsFor(c, 7, pb::ABS_FNN), "learner");  // another architecture
  pb::Weights huge = WeightsFor(c, 8);
  huge.set_version(wire::kMaxWeightsVersion + 1);
  f.weights.Push(huge, "learner");
  ASSERT_TRUE(f.runner.Step(0ms));
  EXPECT_EQ(f.runner.loop().policy_version(), 5u);
  EXPECT_EQ(f.steps.messages.back().records(0).policy_version(), 5u);
}

// With actor.shield_horizon_s, the records hold the actions flown: replaying them in a fresh env
// of the same seed, a shield of the same settings overrides nothing that the records do not
// already hold, and each episode report counts the overrides that shield counts.
TEST(ActorRunnerTest, AShieldedActorRecordsTheActionFlownAndCountsItsOverrides) {
  SetTorchThreads(1);
  pb::Config c = SmallConfig();
  c.mutable_env()->set_num_aircraft(10);
  c.mutable_env()->set_episode_steps(12);
  c.mutable_actor()->set_shield_horizon_s(600);
  Fixture f(c);
  f.permit.Push(Permit(true), "replay");
  f.weights.Push(WeightsFor(c, 1), "learner");
  for (int k = 0; k < 12; ++k) ASSERT_TRUE(f.runner.Step(0ms));
  ASSERT_EQ(f.episodes.messages.size(), 2u);
  const sim::EnvParams params = sim::ResolveEnvParams(c.env());
  const auto mvp = sim::ParseMvpName(c.actor().shield_mvp());
  ASSERT_TRUE(mvp.has_value());
  const wire::RunLimits limits = wire::RunLimitsFor(c);
  for (uint32_t e = 0; e < 2; ++e) {
    sim::Env env(params, sim::EnvSeed(c.run().seed(), 3, e));
    env.Reset();
    sim::Shield shield(params, *mvp, 600);
    shield.BeginEpisode(env.scene());
    int64_t changed = 0;
    for (const pb::StepBatch& b : f.steps.messages) {
      for (const pb::StepRecord& r : b.records()) {
        if (r.env_id() != e || r.action_size() == 0) continue;
        std::vector<double> flown(r.action().begin(), r.action().end());
        std::vector<double> again = flown;
        shield.Apply(env.scene(), env.kinematics(), again);
        for (const int i : shield.last_overridden()) {
          for (const int col : {2 * i, 2 * i + 1}) {
            EXPECT_NEAR(flown[col], again[col], 1e-6) << "env " << e << " step " << r.step_index();
          }
        }
        changed += static_cast<int64_t>(shield.last_overridden().size());
        env.Step(flown);
      }
    }
    const pb::EpisodeReport& rep = f.episodes.messages[e];
    ASSERT_EQ(rep.env_id(), e);
    EXPECT_GT(changed, 0) << "a 600 s horizon with 10 aircraft overrides some";
    EXPECT_EQ(rep.shield_overrides(), changed);
    EXPECT_EQ(wire::CheckEpisodeReport(rep, "actor-3", limits), "");
  }
  EXPECT_GT(f.runner.loop().shield_decisions(), f.runner.loop().shield_overrides());
}

TEST(ActorRunnerTest, RunStopsOnTheControlTopicWithALedger) {
  SetTorchThreads(1);
  const pb::Config c = SmallConfig();
  Fixture f(c);
  f.permit.Push(Permit(true), "replay");
  f.weights.Push(WeightsFor(c, 1), "learner");
  pb::RunControl stop;
  stop.set_stop(true);
  // The learner's stop comes with the 4th look at the control topic: after two steps.
  f.control.before_take = [&](QueueSubscriber<pb::RunControl>& q) {
    if (q.takes == 4) q.Push(stop, "learner");
  };
  const pb::ActorLedger ledger = f.runner.Run();
  EXPECT_TRUE(f.runner.Stopped());
  EXPECT_EQ(ledger.first_weights_version(), 1);
  EXPECT_EQ(ledger.env_steps(), 2 * 2);
  EXPECT_EQ(ledger.messages(), 2);
  EXPECT_EQ(ledger.env_steps(), f.runner.loop().env_steps());
  EXPECT_EQ(ledger.records(), f.runner.loop().records_published());
}

TEST(ActorRunnerTest, RunWaitsForTheReplayBeforeSending) {
  SetTorchThreads(1);
  const pb::Config c = SmallConfig();
  Fixture f(c);
  int waits = 0;
  f.steps.on_wait = [&] {  // no replay service matches; the test stops the run after 3 looks
    if (++waits == 3) f.stop = true;
    return false;
  };
  f.permit.Push(Permit(true), "replay");
  f.weights.Push(WeightsFor(c, 1), "learner");
  f.runner.Run();
  EXPECT_EQ(waits, 3);
  EXPECT_TRUE(f.steps.messages.empty()) << "records sent before the replay matched";
}

}  // namespace
}  // namespace skysep::actor
