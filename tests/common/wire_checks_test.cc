#include "common/wire_checks.h"

#include <climits>
#include <cmath>
#include <cstdint>

#include <gtest/gtest.h>

#include "common/sim/env.h"

namespace skysep::wire {
namespace {

pb::StepRecord Good(int n) {
  pb::StepRecord r;
  r.set_num_aircraft(n);
  r.set_step_index(3);
  for (int i = 0; i < n; ++i) {
    for (float v : {1000.f, -2000.f, 1.5f, 230.f, 5e5f, 5e5f}) r.add_state(v);
    r.add_action(0.5f);
    r.add_action(-1.f);
    r.add_reward(-0.1f);
  }
  return r;
}

TEST(ValidateTest, WellFormedRecordsPass) {
  RecordLimits l;
  l.num_aircraft = 3;
  EXPECT_EQ(CheckStepRecord(Good(3), l), "");
  pb::StepRecord final_state = Good(3);
  final_state.clear_action();
  final_state.clear_reward();
  EXPECT_EQ(CheckStepRecord(final_state, l), "");
}

// Rewards are penalties: a step record with a positive reward is forged.
TEST(ValidateTest, APositiveRewardIsRefused) {
  RecordLimits l;
  l.num_aircraft = 3;
  l.max_reward = 1e-6;
  EXPECT_EQ(CheckStepRecord(Good(3), l), "");
  pb::StepRecord r = Good(3);
  r.set_reward(1, 19.3f);
  EXPECT_NE(CheckStepRecord(r, l).find("reward[1] = 19.3: no step of this run scores above"),
            std::string::npos)
      << CheckStepRecord(r, l);
}

TEST(ValidateTest, MixedTrafficAcceptsEveryCountInItsRange) {
  RecordLimits l;
  l.num_aircraft = 6;
  l.min_aircraft = 3;
  for (int n : {3, 4, 6}) EXPECT_EQ(CheckStepRecord(Good(n), l), "") << n;
  EXPECT_EQ(CheckStepRecord(Good(2), l), "num_aircraft = 2: this run has 3 to 6");
  EXPECT_EQ(CheckStepRecord(Good(7), l), "num_aircraft = 7: this run has 3 to 6");
  pb::StepRecord short_state = Good(4);
  short_state.mutable_state()->RemoveLast();
  EXPECT_NE(CheckStepRecord(short_state, l).find("state has 23 values: must have 24"),
            std::string::npos);
}

TEST(ValidateTest, EachKindOfBadRecordIsNamed) {
  RecordLimits l;
  l.num_aircraft = 3;
  auto check = [&](auto mutate) {
    pb::StepRecord r = Good(3);
    mutate(&r);
    return CheckStepRecord(r, l);
  };
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_num_aircraft(4); }).find("num_aircraft = 4"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_step_index(151); }).find("step_index = 151"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->mutable_state()->RemoveLast(); }).find("state has 17"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_state(4, NAN); }).find("must be finite"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_state(0, 1e12f); }).find("|position|"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_state(2, -1.f); }).find("track"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_action(1, 1.5f); }).find("action[1] = 1.5"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_action(0, NAN); }).find("action[0]"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->mutable_reward()->RemoveLast(); }).find("reward 2"),
            std::string::npos);
  EXPECT_NE(check([](pb::StepRecord* r) { r->set_reward(0, INFINITY); }).find("reward[0]"),
            std::string::npos);
}

TEST(ValidateTest, RewardsBeyondWhatAStepCanEarnAreRefused) {
  RecordLimits l;
  l.num_aircraft = 3;
  l.max_abs_reward = 2.5;
  pb::StepRecord r = Good(3);
  r.set_reward(1, -2.4f);
  EXPECT_EQ(CheckStepRecord(r, l), "");
  r.set_reward(1, -3e38f);
  EXPECT_NE(CheckStepRecord(r, l).find("reward[1] = -3e+38: must be finite, |r| <= 2.5"),
            std::string::npos)
      << CheckStepRecord(r, l);
}

RunLimits Limits3() {
  RunLimits l;
  l.record.num_aircraft = 3;
  l.record.episode_steps = 150;
  l.record.max_abs_reward = 2.5;
  l.max_batch_size = 64;
  l.num_envs = 4;
  return l;
}

TEST(WireChecksTest, RunLimitsFollowTheConfig) {
  pb::Config c;
  c.mutable_env()->set_num_aircraft(20);
  c.mutable_learner()->set_batch_size(512);
  c.mutable_actor()->set_num_envs(8);
  const RunLimits l = RunLimitsFor(c);
  EXPECT_EQ(l.record.num_aircraft, 20);
  EXPECT_EQ(l.max_batch_size, 512);
  EXPECT_EQ(l.num_envs, 8);
  // Paper profile: drift weight -0.1, intrusion weight -1 per intruder: 0.1 pi + 19.
  EXPECT_NEAR(l.record.max_abs_reward, 19.0 + 0.1 * M_PI, 0.05);
  EXPECT_LE(l.record.max_reward, 1e-6);  // penalties only: a positive reward is forged
}

TEST(WireChecksTest, SenderNamesOfActors) {
  EXPECT_EQ(ActorIdOf("actor-0"), 0);
  EXPECT_EQ(ActorIdOf("actor-100000"), 100000);
  EXPECT_EQ(ActorIdOf("actor-100001"), -1);
  EXPECT_EQ(ActorIdOf("actor-"), -1);
  EXPECT_EQ(ActorIdOf("actor-1x"), -1);
  EXPECT_EQ(ActorIdOf("learner"), -1);
  EXPECT_EQ(ActorIdOf("actor-99999999999999999999"), -1);
}

TEST(WireChecksTest, BatchRequestsAreBounded) {
  const RunLimits l = Limits3();
  pb::BatchRequest r;
  r.set_batch_mode(pb::JOINT_STEPS);
  r.set_batch_size(64);
  EXPECT_EQ(CheckBatchRequest(r, "learner", l), "");
  EXPECT_NE(CheckBatchRequest(r, "actor-0", l).find("only the run's learner"), std::string::npos);
  for (int size : {0, -1, INT32_MIN, 65, INT32_MAX}) {
    r.set_batch_size(size);
    EXPECT_NE(CheckBatchRequest(r, "learner", l).find("must be in [1, 64]"), std::string::npos)
        << size;
  }
  r.set_batch_size(1);
  r.set_batch_mode(7);
  EXPECT_NE(CheckBatchRequest(r, "learner", l).find("batch_mode = 7"), std::string::npos);
  // A sampling stream names a learner rank: below learner.num_learners.
  r.set_batch_mode(pb::JOINT_STEPS);
  RunLimits two = l;
  two.num_learners = 2;
  r.set_stream(1);
  EXPECT_EQ(CheckBatchRequest(r, "learner", two), "");
  EXPECT_NE(
      CheckBatchRequest(r, "learner", l).find("stream = 1: must be < 1 (learner.num_learners)"),
      std::string::npos);
  r.set_stream(UINT32_MAX);
  EXPECT_NE(CheckBatchRequest(r, "learner", two).find("must be < 2"), std::string::npos);
}

pb::SampledBatch GoodBatch(int count, bool rows) {
  pb::SampledBatch b;
  b.set_batch_mode(rows ? pb::AGENT_ROWS : pb::JOINT_STEPS);
  for (int k = 0; k < count; ++k) {
    *b.add_states() = Good(3);
    pb::StepRecord next = Good(3);
    next.clear_action();
    next.clear_reward();
    *b.add_next_states() = next;
    if (rows) b.add_agents(k % 3);
  }
  return b;
}

TEST(WireChecksTest, SampledBatchesMustBeWholeAndConsistent) {
  const RunLimits l = Limits3();
  EXPECT_EQ(CheckSampledBatch(GoodBatch(5, false), "replay", l), "");
  EXPECT_EQ(CheckSampledBatch(GoodBatch(5, true), "replay", l), "");
  EXPECT_NE(CheckSampledBatch(GoodBatch(5, false), "learner", l).find("replay service"),
            std::string::npos);
  EXPECT_NE(CheckSampledBatch(pb::SampledBatch(), "replay", l).find("states has 0 transitions"),
            std::string::npos);
  EXPECT_NE(CheckSampledBatch(GoodBatch(65, false), "replay", l).find("must be in [1, 64]"),
            std::string::npos);
  pb::SampledBatch b = GoodBatch(5, true);
  b.mutable_agents()->RemoveLast();
  EXPECT_NE(CheckSampledBatch(b, "replay", l).find("5 states, 5 next states and 4 agents"),
            std::string::npos);
  b = GoodBatch(5, true);
  b.set_agents(2, 3);
  EXPECT_NE(CheckSampledBatch(b, "replay", l).find("agents[2] = 3: must be in [0, 3)"),
            std::string::npos);
  b = GoodBatch(5, false);
  b.mutable_states(4)->set_state(3, NAN);
  EXPECT_NE(CheckSampledBatch(b, "replay", l).find("states[4]: state[3] = nan"), std::string::npos)
      << CheckSampledBatch(b, "replay", l);
  b = GoodBatch(5, false);
  b.mutable_states(1)->clear_action();
  b.mutable_states(1)->clear_reward();
  EXPECT_NE(CheckSampledBatch(b, "replay", l).find("states[1]: a final state"), std::string::npos);
  b = GoodBatch(5, false);
  *b.mutable_next_states(0) = Good(2);
  EXPECT_NE(CheckSampledBatch(b, "replay", l).find("next_states[0]"), std::string::npos);
}

TEST(WireChecksTest, EpisodeReportsMustBePlausibleAndFromTheActorTheyName) {
  const RunLimits l = Limits3();
  pb::EpisodeReport m;
  m.set_actor_id(2);
  m.set_env_id(3);
  m.set_reward(-150 * 2.5);
  m.set_intrusions(150);
  m.set_drift_deg(180);
  EXPECT_EQ(CheckEpisodeReport(m, "actor-2", l), "");
  EXPECT_NE(CheckEpisodeReport(m, "actor-1", l).find("actor_id = 2: the sender is actor-1"),
            std::string::npos);
  EXPECT_NE(CheckEpisodeReport(m, "learner", l).find("only the run's actors"), std::string::npos);
  const auto with = [&](auto mutate) {
    pb::EpisodeReport r = m;
    mutate(&r);
    return CheckEpisodeReport(r, "actor-2", l);
  };
  EXPECT_NE(with([](pb::EpisodeReport* r) { r->set_env_id(4); }).find("env_id = 4: must be < 4"),
            std::string::npos);
  EXPECT_NE(with([](pb::EpisodeReport* r) { r->set_reward(3e38); }).find("reward = 3e+38"),
            std::string::npos);
  EXPECT_NE(
      with([](pb::EpisodeReport* r) { r->set_reward(NAN); }).find("reward = nan: must be finite"),
      std::string::npos);
  EXPECT_NE(with([](pb::EpisodeReport* r) { r->set_intrusions(-1); }).find("intrusions = -1"),
            std::string::npos);
  EXPECT_NE(with([](pb::EpisodeReport* r) { r->set_drift_deg(181); }).find("drift_deg = 181"),
            std::string::npos);
  EXPECT_NE(with([](pb::EpisodeReport* r) {
              r->set_policy_version(~uint64_t{0});
            }).find("policy_version"),
            std::string::npos);
}

// The safety measures: within what the run's pairs, steps and time step allow, with the actor's
// own rounding (it sums dt/3600 per aircraft and step) accepted.
TEST(WireChecksTest, EpisodeSafetyMeasuresAreBounded) {
  pb::Config c;
  c.mutable_env()->set_num_aircraft(6);
  c.mutable_env()->set_episode_steps(60);
  const RunLimits l = RunLimitsFor(c);
  sim::Env env(sim::ResolveEnvParams(c.env()), 5);
  env.Reset();
  const std::vector<double> zero(12, 0.0);
  while (!env.done()) env.Step(zero);
  const sim::EpisodeMetrics em = env.episode_metrics();
  pb::EpisodeReport m;
  m.set_reward(em.reward);
  m.set_intrusions(em.intrusions);
  m.set_drift_deg(em.drift_deg);
  m.set_los_events(em.safety.los_events);
  m.set_aircraft_hours(em.safety.aircraft_hours);
  m.set_min_separation_frac(em.safety.min_separation_frac());
  EXPECT_EQ(CheckEpisodeReport(m, "actor-0", l), "");
  const auto with = [&](auto mutate) {
    pb::EpisodeReport r = m;
    mutate(&r);
    return CheckEpisodeReport(r, "actor-0", l);
  };
  // 15 pairs x 60 steps.
  EXPECT_EQ(with([](pb::EpisodeReport* r) { r->set_los_events(900); }), "");
  EXPECT_NE(with([](pb::EpisodeReport* r) {
              r->set_los_events(901);
            }).find("los_events = 901: must be in [0, 900]"),
            std::string::npos);
  EXPECT_NE(with([](pb::EpisodeReport* r) {
              r->set_reward(19.3);
            }).find("no episode of this run scores above"),
            std::string::npos);
  EXPECT_NE(
      with([](pb::EpisodeReport* r) { r->set_aircraft_hours(0.51); }).find("aircraft_hours = 0.51"),
      std::string::npos);
  EXPECT_NE(with([](pb::EpisodeReport* r) {
              r->set_min_separation_frac(-0.1);
            }).find("min_separation_frac"),
            std::string::npos);
  EXPECT_NE(
      with([](pb::EpisodeReport* r) { r->set_aircraft_hours(INFINITY); }).find("must be finite"),
      std::string::npos);
  // 6 aircraft x 60 steps.
  EXPECT_EQ(with([](pb::EpisodeReport* r) { r->set_shield_overrides(360); }), "");
  EXPECT_NE(with([](pb::EpisodeReport* r) {
              r->set_shield_overrides(361);
            }).find("shield_overrides = 361: must be in [0, 360]"),
            std::string::npos);
  EXPECT_NE(
      with([](pb::EpisodeReport* r) { r->set_shield_overrides(-1); }).find("shield_overrides"),
      std::string::npos);
}

// Statuses report rates and fractions in range: a forged negative or absurd rate is refused.
TEST(WireChecksTest, StatusRatesAndFractionsAreInRange) {
  pb::LearnerStatus ls;
  ls.set_updates_per_s(12);
  ls.set_wait_fraction(0.5);
  ls.set_num_learners(1);
  ls.set_precision("bf16");
  EXPECT_EQ(CheckLearnerStatus(ls, "learner"), "");
  pb::LearnerStatus bad = ls;
  bad.set_updates_per_s(-1);
  EXPECT_NE(CheckLearnerStatus(bad, "learner").find("updates_per_s = -1"), std::string::npos);
  bad = ls;
  bad.set_wait_fraction(1e300);
  EXPECT_NE(CheckLearnerStatus(bad, "learner").find("wait_fraction"), std::string::npos);
  bad = ls;
  bad.set_precision("fp64");
  EXPECT_NE(CheckLearnerStatus(bad, "learner").find("precision"), std::string::npos);
  pb::ReplayStatus rs;
  rs.set_inserts_per_s(-5);
  EXPECT_NE(CheckReplayStatus(rs, "replay").find("inserts_per_s = -5"), std::string::npos);
  const RunLimits l = Limits3();
  pb::ActorStatus as;
  as.set_actor_id(1);
  as.set_num_envs(4);
  as.set_held_fraction(0.5);
  EXPECT_EQ(CheckActorStatus(as, "actor-1", l), "");
  EXPECT_NE(CheckActorStatus(as, "actor-2", l).find("actor_id = 1"), std::string::npos);
  pb::ActorStatus a2 = as;
  a2.set_num_envs(5);
  EXPECT_NE(CheckActorStatus(a2, "actor-1", l).find("num_envs = 5"), std::string::npos);
  a2 = as;
  a2.set_held_fraction(1.5);
  EXPECT_NE(CheckActorStatus(a2, "actor-1", l).find("held_fraction = 1.5"), std::string::npos);
  a2 = as;
  a2.set_transitions_per_s(-1);
  EXPECT_NE(CheckActorStatus(a2, "actor-1", l).find("transitions_per_s"), std::string::npos);
}

TEST(WireChecksTest, ControlWeightsAndPermitsOnlyFromTheirRole) {
  pb::Weights w;
  w.set_version(10);
  w.set_blob("x");
  EXPECT_EQ(CheckWeights(w, "learner"), "");
  EXPECT_NE(CheckWeights(w, "actor-0"), "");
  w.set_version(~uint64_t{0});
  EXPECT_NE(CheckWeights(w, "learner").find("must be <= 2^40"), std::string::npos);
  w.set_version(1);
  w.clear_blob();
  EXPECT_EQ(CheckWeights(w, "learner"), "blob is empty");
  EXPECT_EQ(CheckRunControl(pb::RunControl(), "learner"), "");
  EXPECT_NE(CheckRunControl(pb::RunControl(), "replay"), "");
  pb::InsertPermit p;
  EXPECT_EQ(CheckInsertPermit(p, "replay"), "");
  EXPECT_NE(CheckInsertPermit(p, "learner"), "");
  p.set_inserted_transitions(-5);
  EXPECT_NE(CheckInsertPermit(p, "replay").find("inserted_transitions = -5"), std::string::npos);
  p.set_inserted_transitions(0);
  pb::SenderSequence* q = p.add_last_step_messages();
  q->set_sender("actor-2");
  q->set_seq(17);
  EXPECT_EQ(CheckInsertPermit(p, "replay"), "");
  q->set_sender("mallory");
  EXPECT_NE(CheckInsertPermit(p, "replay").find("last_step_messages names 'mallory': not an actor"),
            std::string::npos);
  pb::LearnerStatus ls;
  EXPECT_EQ(CheckLearnerStatus(ls, "learner"), "");
  ls.set_alpha(NAN);
  EXPECT_NE(CheckLearnerStatus(ls, "learner").find("alpha = nan"), std::string::npos);
  ls.set_alpha(1);
  ls.set_num_learners(2);
  ls.set_rank(1);
  EXPECT_EQ(CheckLearnerStatus(ls, "learner"), "");
  for (const auto& [rank, size] : {std::pair{2, 2}, {-1, 2}, {0, 65}, {1, 0}}) {
    ls.set_rank(rank);
    ls.set_num_learners(size);
    EXPECT_NE(CheckLearnerStatus(ls, "learner").find("need 0 <= rank < num_learners <= 64"),
              std::string::npos)
        << rank << " of " << size;
  }
  ls.set_rank(0);
  ls.set_num_learners(1);
  ls.set_collective_fraction(INFINITY);
  EXPECT_NE(CheckLearnerStatus(ls, "learner").find("collective_fraction = inf"), std::string::npos);
  pb::ReplayStatus rs;
  EXPECT_EQ(CheckReplayStatus(rs, "replay"), "");
  rs.set_transitions(-1);
  EXPECT_NE(CheckReplayStatus(rs, "replay").find("transitions = -1"), std::string::npos);
}

TEST(WireChecksTest, StepBatchesAreTheNamedActorsOwn) {
  const RunLimits l = Limits3();
  pb::StepBatch b;
  *b.add_records() = Good(3);
  b.mutable_records(0)->set_actor_id(4);
  EXPECT_EQ(CheckStepBatch(b, "actor-4", l), "");
  EXPECT_NE(CheckStepBatch(b, "actor-5", l).find("records[0].actor_id = 4: the sender is actor-5"),
            std::string::npos);
  EXPECT_NE(CheckStepBatch(pb::StepBatch(), "actor-4", l).find("records has 0 entries"),
            std::string::npos);
}

TEST(WireChecksTest, LearnerStoreMessagesAreTheGroupsOwnAndBounded) {
  RunLimits l;
  l.num_learners = 3;
  pb::StoreRequest r;
  r.set_rank(2);
  r.set_op(pb::StoreRequest::SET);
  r.add_keys("gloo/0");
  r.set_value(std::string(100, 'v'));
  EXPECT_EQ(CheckStoreRequest(r, "learner", l), "");
  EXPECT_NE(CheckStoreRequest(r, "actor-0", l).find("only the run's learner"), std::string::npos);
  pb::StoreRequest bad = r;
  bad.set_rank(0);  // rank 0 answers itself
  EXPECT_NE(CheckStoreRequest(bad, "learner", l).find("rank = 0: must be in [1, 3)"),
            std::string::npos);
  bad.set_rank(3);
  EXPECT_NE(CheckStoreRequest(bad, "learner", l).find("rank = 3"), std::string::npos);
  bad = r;
  bad.add_keys("second");  // SET takes one key
  EXPECT_NE(CheckStoreRequest(bad, "learner", l).find("keys: 2 for op SET: must be 1"),
            std::string::npos);
  bad = r;
  bad.set_op(pb::StoreRequest::CHECK);
  for (int k = 0; k < kMaxStoreKeys; ++k) bad.add_keys("k" + std::to_string(k));
  EXPECT_NE(CheckStoreRequest(bad, "learner", l).find("must be 1 to 64"), std::string::npos);
  bad = r;
  bad.set_keys(0, std::string(kMaxStoreKeyBytes + 1, 'k'));
  EXPECT_NE(CheckStoreRequest(bad, "learner", l).find("a key of 1025 bytes"), std::string::npos);
  bad = r;
  bad.set_value(std::string(kMaxStoreValueBytes + 1, 'v'));
  EXPECT_NE(CheckStoreRequest(bad, "learner", l).find("at most"), std::string::npos);
  bad = r;
  bad.set_op(static_cast<pb::StoreRequest::Op>(99));
  EXPECT_NE(CheckStoreRequest(bad, "learner", l).find("op = 99: unknown"), std::string::npos);
  pb::StoreRequest count;
  count.set_rank(1);
  count.set_op(pb::StoreRequest::NUM_KEYS);
  EXPECT_EQ(CheckStoreRequest(count, "learner", l), "");

  pb::StoreReply a;
  a.set_rank(1);
  a.set_value("x");
  EXPECT_EQ(CheckStoreReply(a, "learner", l), "");
  EXPECT_NE(CheckStoreReply(a, "replay", l).find("only the run's learner"), std::string::npos);
  a.set_rank(0);
  EXPECT_NE(CheckStoreReply(a, "learner", l).find("rank = 0"), std::string::npos);
}

}  // namespace
}  // namespace skysep::wire
