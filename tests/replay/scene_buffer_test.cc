#include "replay/scene_buffer.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace skysep::replay {
namespace {

// Inserts one episode of `steps` transitions of 2 aircraft on `stream`; state x = a tag.
void InsertEpisode(SceneBuffer* b, uint64_t stream, uint64_t episode, int steps, float tag) {
  std::vector<float> state(2 * kStateFloats), action(4, 0.5f), reward(2, -1.f);
  for (int t = 0; t <= steps; ++t) {
    state[0] = tag + t;
    StepRecordView r;
    r.stream = stream;
    r.episode = episode;
    r.step_index = t;
    r.num_aircraft = 2;
    r.state = state;
    if (t < steps) {
      r.action = action;
      r.reward = reward;
    }
    ASSERT_TRUE(b->Insert(r));
  }
}

TEST(SceneBufferTest, LinksNextStatesWithoutStoringThemTwice) {
  SceneBuffer b(1000, 2);
  InsertEpisode(&b, 0, 0, 3, 100.f);
  EXPECT_EQ(b.records(), 4);        // 3 transitions + the final state
  EXPECT_EQ(b.transitions(), 3 * 2);
  sim::Rng rng(1);
  for (const auto& ref : b.SampleJointSteps(50, &rng)) {
    sim::Scene s, next;
    b.ReadScene(ref.slot, &s);
    b.ReadNextScene(ref.slot, &next);
    EXPECT_DOUBLE_EQ(next.x[0], s.x[0] + 1);
    EXPECT_LT(s.x[0], 103.0) << "the final state is never sampled as a transition";
  }
}

TEST(SceneBufferTest, InterleavedStreamsLinkWithinTheirOwnStream) {
  SceneBuffer b(1000, 2);
  std::vector<float> state(2 * kStateFloats), action(4), reward(2);
  for (int t = 0; t < 5; ++t) {
    for (uint64_t stream : {7u, 9u}) {
      state[0] = static_cast<float>(stream * 100 + t);
      StepRecordView r{stream, 0, t, 2, state, action, reward, 0};
      ASSERT_TRUE(b.Insert(r));
    }
  }
  sim::Rng rng(2);
  for (const auto& ref : b.SampleJointSteps(100, &rng)) {
    sim::Scene s, next;
    b.ReadScene(ref.slot, &s);
    b.ReadNextScene(ref.slot, &next);
    EXPECT_DOUBLE_EQ(next.x[0], s.x[0] + 1);
  }
}

TEST(SceneBufferTest, AGapBreaksTheLink) {
  SceneBuffer b(1000, 2);
  std::vector<float> state(2 * kStateFloats), action(4), reward(2);
  for (int t : {0, 1, 3}) {  // step 2 was lost
    StepRecordView r{1, 0, t, 2, state, action, reward, 0};
    b.Insert(r);
  }
  EXPECT_EQ(b.transitions(), 2);  // only 0 -> 1
}

TEST(SceneBufferTest, WrapsAroundAtCapacity) {
  SceneBuffer b(10 * 2, 2);  // 10 records
  EXPECT_EQ(b.capacity_records(), 10);
  for (uint64_t e = 0; e < 5; ++e) InsertEpisode(&b, 0, e, 4, 1000.f * e);
  EXPECT_EQ(b.inserted_records(), 25);
  EXPECT_EQ(b.records(), 10);
  sim::Rng rng(3);
  for (const auto& ref : b.SampleJointSteps(200, &rng)) {
    sim::Scene s;
    b.ReadScene(ref.slot, &s);
    EXPECT_GE(s.x[0], 3000.0) << "only the two newest episodes remain";
  }
}

TEST(SceneBufferTest, RejectsRecordsOfTheWrongShape) {
  SceneBuffer b(100, 2);
  std::vector<float> state(3 * kStateFloats);
  StepRecordView r{0, 0, 0, 3, state, {}, {}, 0};
  EXPECT_FALSE(b.Insert(r));
  EXPECT_EQ(b.inserted_records(), 0);
}

TEST(SceneBufferTest, SamplingIsUniform) {
  const int kEpisodes = 50, kSteps = 20;
  SceneBuffer u(100000, 2);
  for (int e = 0; e < kEpisodes; ++e) InsertEpisode(&u, 0, e, kSteps, 0.f);
  sim::Rng rng(42);
  std::vector<int> hits(static_cast<size_t>(u.records()), 0);
  const int draws = 200000;
  for (const auto& ref : u.SampleJointSteps(draws, &rng)) ++hits[static_cast<size_t>(ref.slot)];
  // Chi-square over the 1000 transition slots (final states must get no hit).
  double chi2 = 0;
  const double expect = static_cast<double>(draws) / (kEpisodes * kSteps);
  int cells = 0;
  for (size_t slot = 0; slot < hits.size(); ++slot) {
    if (slot % (kSteps + 1) == kSteps) {
      EXPECT_EQ(hits[slot], 0);
      continue;
    }
    chi2 += (hits[slot] - expect) * (hits[slot] - expect) / expect;
    ++cells;
  }
  // 999 degrees of freedom: mean 999, sd ~44.7; 1200 is ~4.5 sd.
  EXPECT_EQ(cells, 1000);
  EXPECT_LT(chi2, 1200.0);
  EXPECT_GT(chi2, 800.0);
  // Agent rows cover both aircraft evenly.
  int first = 0;
  for (const auto& ref : u.SampleAgentRows(20000, &rng)) first += ref.agent == 0;
  EXPECT_NEAR(first / 20000.0, 0.5, 0.02);
}

TEST(SceneBufferTest, MemoryPerJointStepAtTwentyAircraft) {
  SceneBuffer b(20000000, 20);
  std::vector<float> state(20 * kStateFloats), action(40), reward(20);
  for (int t = 0; t < 5000; ++t) {
    StepRecordView r{0, 0, t, 20, state, action, reward, 0};
    b.Insert(r);
  }
  // 20 aircraft x 9 floats = 720 bytes of data per joint step, allocated in 4096-record chunks.
  const double per_record = static_cast<double>(b.allocated_bytes()) / 8192;
  EXPECT_LT(per_record, 800.0);
  EXPECT_GT(per_record, 720.0);
  // At full default capacity (1e6 joint steps) that is under 2 GB.
  EXPECT_LT(per_record * b.capacity_records(), 2e9);
}

}  // namespace
}  // namespace skysep::replay
