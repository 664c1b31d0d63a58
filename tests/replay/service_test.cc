#include "replay/service.h"

#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/sim/env.h"
#include "common/sim/reference_policies.h"
#include "tests/testing/episodes.h"

namespace skysep::replay {
namespace {

using namespace std::chrono_literals;

pb::StepBatch Episode(uint32_t actor, uint64_t episode, int n = 4, int steps = 10) {
  return testing::EpisodeBatch(actor, episode, n, steps);
}

pb::ReplayConfig Config(int64_t min_size, double spi = 0, double error_buffer = 10) {
  pb::ReplayConfig c;
  c.set_capacity_transitions(100000);
  c.set_min_size_transitions(min_size);
  c.set_samples_per_insert(spi);
  c.set_error_buffer(error_buffer);
  return c;
}

wire::RecordLimits Limits() {
  wire::RecordLimits l;
  l.num_aircraft = 4;
  l.episode_steps = 10;
  return l;
}

TEST(ReplayServiceTest, StoresValidRecordsAndCountsBadOnes) {
  ReplayService s(Config(4), Limits(), 1, 0);
  pb::StepBatch b = Episode(0, 0);
  b.mutable_records(3)->set_action(0, 7.f);   // out of range
  b.mutable_records(5)->set_num_aircraft(5);  // wrong shape
  EXPECT_EQ(s.Insert(b, 0ms), 11 - 2);
  const pb::ReplayStatus st = s.Status();
  EXPECT_EQ(st.dropped_records(), 2);
  EXPECT_GT(st.transitions(), 0);
  EXPECT_GT(st.resident_bytes(), 0);
}

TEST(ReplayServiceTest, SamplesCarryStateActionRewardAndNextState) {
  ReplayService s(Config(4), Limits(), 2, 0);
  const pb::StepBatch b = Episode(1, 0);
  ASSERT_EQ(s.Insert(b, 0ms), 11);
  const auto joint = s.Sample(pb::JOINT_STEPS, 8, 100ms);
  ASSERT_TRUE(joint.has_value());
  ASSERT_EQ(joint->states_size(), 8);
  for (int k = 0; k < 8; ++k) {
    const auto& st = joint->states(k);
    // Find the inserted record with this state; its successor must be the next state.
    bool found = false;
    for (int t = 0; t + 1 < b.records_size(); ++t) {
      if (b.records(t).state(0) != st.state(0)) continue;
      found = true;
      EXPECT_EQ(joint->next_states(k).state(0), b.records(t + 1).state(0));
      EXPECT_EQ(st.action(1), b.records(t).action(1));
      EXPECT_EQ(st.reward(2), b.records(t).reward(2));
    }
    EXPECT_TRUE(found);
  }
  const auto rows = s.Sample(pb::AGENT_ROWS, 16, 100ms);
  ASSERT_TRUE(rows.has_value());
  EXPECT_EQ(rows->agents_size(), 16);
}

TEST(ReplayServiceTest, ActorsWaitWhenAheadOfTheLearner) {
  // One agent transition sampled per one inserted; 40 transitions form the minimum; the
  // inserts-minus-samples difference may range over [40 - 50, 40 + 50]. An episode adds 40.
  ReplayService s(Config(40, 1.0, 50), Limits(), 3, 1.0);
  EXPECT_EQ(s.Insert(Episode(0, 0), 0ms), 11);   // diff 40
  EXPECT_EQ(s.Insert(Episode(0, 1), 0ms), 11);   // diff 80
  EXPECT_EQ(s.Insert(Episode(0, 2), 10ms), -1);  // would reach 120 > 90: waits, times out
  EXPECT_TRUE(s.Sample(pb::AGENT_ROWS, 40, 10ms).has_value());  // diff 40
  EXPECT_EQ(s.Insert(Episode(0, 2), 10ms), 11);
  const pb::ReplayStatus st = s.Status();
  EXPECT_EQ(st.insert_wait_count(), 1);
  EXPECT_GT(st.insert_wait_s(), 0.0);
}

TEST(ReplayServiceTest, LearnerWaitsForMinimumSize) {
  ReplayService s(Config(1000), Limits(), 4, 0);
  s.Insert(Episode(0, 0), 0ms);
  EXPECT_FALSE(s.Sample(pb::JOINT_STEPS, 1, 10ms).has_value());
  EXPECT_EQ(s.Status().sample_wait_count(), 1);
}

TEST(ReplayServiceTest, RestoredTableKeepsTheRatioAndItsSamples) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("skysep_service_" + std::to_string(::getpid()) + ".skyrt"))
                               .string();
  ReplayService a(Config(40, 1.0, 50), Limits(), 3, 1.0);
  ASSERT_EQ(a.Insert(Episode(0, 0), 0ms), 11);                  // diff 40
  ASSERT_EQ(a.Insert(Episode(0, 1), 0ms), 11);                  // diff 80
  ASSERT_TRUE(a.Sample(pb::AGENT_ROWS, 40, 10ms).has_value());  // diff 40
  a.Save(path);

  ReplayService b(Config(40, 1.0, 50), Limits(), 99, 1.0);
  EXPECT_EQ(b.Restore(path), a.Transitions());
  EXPECT_EQ(b.InsertedTransitions(), 0) << "this session inserted nothing yet";
  // The ratio goes on where it was: one more sample of 40 is allowed (diff 0 >= -10), the next
  // is not, and an insert may come (40 <= 90); a fresh table would refuse all samples.
  const auto sa = a.Sample(pb::AGENT_ROWS, 40, 10ms);
  const auto sb = b.Sample(pb::AGENT_ROWS, 40, 10ms);
  ASSERT_TRUE(sa.has_value() && sb.has_value());
  EXPECT_EQ(sb->SerializeAsString(), sa->SerializeAsString()) << "same RNG state, same sample";
  EXPECT_FALSE(b.Sample(pb::AGENT_ROWS, 40, 10ms).has_value());
  EXPECT_EQ(b.Insert(Episode(0, 2), 0ms), 11);
  EXPECT_EQ(b.InsertedTransitions(), 40);

  ReplayService other(
      Config(40, 1.0, 50),
      [] {
        wire::RecordLimits l = Limits();
        l.num_aircraft = 5;
        return l;
      }(),
      1, 1.0);
  try {
    other.Restore(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

// A stream's draws depend only on its own requests, and a saved table restores every stream.
TEST(ReplayServiceTest, SamplingStreamsAreIndependentAndRestored) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("skysep_streams_" + std::to_string(::getpid()) + ".skyrt"))
                               .string();
  const auto filled = [] {
    auto s = std::make_unique<ReplayService>(Config(1), Limits(), 3, 0);
    s->InsertNow(Episode(0, 0));
    s->InsertNow(Episode(0, 1));
    return s;
  };
  auto a = filled(), b = filled();
  // Stream 1 on `a` after two draws of stream 0; on `b` with none: the same samples.
  a->Sample(pb::AGENT_ROWS, 5, 0ms, 0);
  a->Sample(pb::AGENT_ROWS, 5, 0ms, 0);
  const auto a1 = a->Sample(pb::AGENT_ROWS, 5, 0ms, 1);
  const auto b1 = b->Sample(pb::AGENT_ROWS, 5, 0ms, 1);
  ASSERT_TRUE(a1 && b1);
  EXPECT_EQ(a1->SerializeAsString(), b1->SerializeAsString());
  EXPECT_NE(a1->SerializeAsString(), a->Sample(pb::AGENT_ROWS, 5, 0ms, 0)->SerializeAsString());
  a->Save(path);
  ReplayService c(Config(1), Limits(), 99, 0);
  c.Restore(path);
  EXPECT_EQ(c.Sample(pb::AGENT_ROWS, 5, 0ms, 1)->SerializeAsString(),
            a->Sample(pb::AGENT_ROWS, 5, 0ms, 1)->SerializeAsString());
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace skysep::replay
