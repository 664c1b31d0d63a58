// The transport seam's parts that need no bus: sequence counting and the in-memory transport.
#include "common/transport.h"

#include <gtest/gtest.h>

#include "common/inproc_transport.h"
#include "common/step_codec.h"
#include "common/sim/scene.h"
#include "proto/wire.pb.h"

namespace skysep {
namespace {

using namespace std::chrono_literals;

TEST(SequenceCounterTest, CountsGapsAndDuplicatesPerWriter) {
  SequenceCounter c;
  EXPECT_TRUE(c.Accept("actor-0", 11, 5));  // the first sets the start: no gap before it
  EXPECT_TRUE(c.Accept("actor-0", 11, 6));
  EXPECT_TRUE(c.Accept("actor-0", 11, 9));   // 7 and 8 lost
  EXPECT_FALSE(c.Accept("actor-0", 11, 9));  // a duplicate
  EXPECT_FALSE(c.Accept("actor-0", 11, 3));  // older than the last: also one
  // A restarted process is a new writer under the same name, starting again at 1.
  EXPECT_TRUE(c.Accept("actor-0", 12, 1));
  EXPECT_TRUE(c.Accept("actor-0", 12, 2));
  // A forger under the real sender's name is another writer: it cannot make the real
  // writer's next message a duplicate.
  EXPECT_TRUE(c.Accept("actor-0", 99, 100));
  EXPECT_TRUE(c.Accept("actor-0", 11, 10));
  const SenderStats& s = c.senders().at("actor-0");
  EXPECT_EQ(s.messages, 7);
  EXPECT_EQ(s.gaps, 2);
  EXPECT_EQ(s.duplicates, 2);
  EXPECT_EQ(s.last_seq, 10u);
  EXPECT_EQ(c.gaps(), 2);
}

TEST(SequenceCounterTest, ASkippedNumberIsNoGap) {
  SequenceCounter c;
  EXPECT_TRUE(c.Accept("learner", 1, 1));
  c.Skip(1, 2);  // dropped for its content (counted elsewhere)
  EXPECT_TRUE(c.Accept("learner", 1, 3));
  EXPECT_EQ(c.gaps(), 0);
}

TEST(InprocTopicTest, EveryReaderGetsEveryMessageInOrderAndTheHookRuns) {
  inproc::Topic<pb::RunControl> topic;
  auto writer = topic.MakeWriter("learner");
  auto a = topic.MakeReader();
  auto b = topic.MakeReader();
  int published = 0;
  topic.OnPublish([&] { ++published; });
  pb::RunControl m;
  writer->Publish(m);
  m.set_stop(true);
  writer->Publish(m);
  EXPECT_EQ(published, 2);
  const auto got = a->Take(0ms);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_FALSE(got[0].message.stop());
  EXPECT_TRUE(got[1].message.stop());
  EXPECT_EQ(got[1].sender, "learner");
  EXPECT_EQ(got[1].seq, 2u);
  EXPECT_TRUE(a->Take(0ms).empty());
  EXPECT_EQ(b->Take(0ms).size(), 2u);
  EXPECT_EQ(a->senders().at("learner").messages, 2);
}

TEST(StepCodecTest, RecordsRoundTripAndTheShapeRuleHolds) {
  sim::Scene s;
  s.Resize(2);
  s.x << 1, 2;
  s.y << 3, 4;
  s.track << 0.5, 1.5;
  s.speed << 210, 240;
  s.target_x << 5, 6;
  s.target_y << 7, 8;
  pb::StepBatch b;
  const std::vector<double> a = {0.5, -2.0, 1.0, 0.0};
  const std::vector<float> r = {-1.f, -0.5f};
  const pb::StepRecord* rec = wire::AppendRecord(&b, 3, 1, 9, 4, 17, s, a, r);
  EXPECT_EQ(rec->state_size(), 2 * wire::kStateFloats);
  EXPECT_EQ(rec->state(wire::kStateFloats + wire::kColSpeed), 240.f);
  EXPECT_EQ(rec->action(1), -1.f) << "actions are clamped to [-1, 1]";
  const wire::StepRecordView v = wire::ViewOf(*rec);
  EXPECT_EQ(v.stream, wire::StreamOf(3, 1));
  EXPECT_EQ(v.policy_version, 17u);
  sim::Scene back;
  wire::UnpackScene(v.state, &back);
  EXPECT_EQ(back.target_y[1], 8);
  EXPECT_EQ(wire::CheckShape(2, v.state.size(), v.action.size(), v.reward.size()), "");
  EXPECT_EQ(wire::CheckShape(2, 12, 0, 0), "");  // a final state
  EXPECT_NE(wire::CheckShape(2, 11, 4, 2), "");
  EXPECT_NE(wire::CheckShape(2, 12, 4, 1), "");
  EXPECT_NE(wire::CheckShape(2, 12, 0, 2), "");
  EXPECT_NE(wire::CheckShape(0, 0, 0, 0), "");
}

}  // namespace
}  // namespace skysep
