// The learner's requesting batch source at its seam: fake request and batch topics, no DDS.
#include "learner/batch_source.h"

#include <gtest/gtest.h>

#include "common/config.h"
#include "tests/testing/fakes.h"

namespace skysep::learner {
namespace {

using namespace std::chrono_literals;
using testing::QueueSubscriber;
using testing::RecordingPublisher;

constexpr int kBatch = 4;

pb::Config Config() {
  pb::Config c = DefaultConfig();
  c.mutable_learner()->set_batch_mode(pb::AGENT_ROWS);
  c.mutable_learner()->set_batch_size(kBatch);
  return c;
}

pb::SampledBatch Answer(uint64_t request_id) {
  pb::SampledBatch b;
  b.set_request_id(request_id);
  b.set_batch_mode(pb::AGENT_ROWS);
  for (int k = 0; k < kBatch; ++k) b.add_states();
  return b;
}

// A replay that answers every request not yet answered at each take: with two requests out,
// both answers come in one take.
struct EagerReplay {
  RecordingPublisher<pb::BatchRequest> requests;
  QueueSubscriber<pb::SampledBatch> batches;
  size_t answered = 0;
  EagerReplay() {
    batches.before_take = [this](QueueSubscriber<pb::SampledBatch>& q) {
      for (; answered < requests.messages.size(); ++answered) {
        q.Push(Answer(requests.messages[answered].request_id()), "replay");
      }
    };
  }
};

TEST(BatchSourceTest, AnswersThatComeTogetherDoNotQueueBatchesWithoutBound) {
  EagerReplay replay;
  RequestOptions o;
  o.prefetch = 2;
  RequestingBatchSource source(Config(), &replay.requests, &replay.batches, o);
  constexpr int kUpdates = 200;
  uint64_t last = 0;
  for (int u = 0; u < kUpdates; ++u) {
    const auto b = source.Next(100ms);
    ASSERT_TRUE(b.has_value()) << "update " << u;
    EXPECT_GT(b->request_id(), last) << "batches are used in the order they were asked for";
    last = b->request_id();
    // Requested = used + held (prefetch): a source that re-requested for every batch in hand
    // asked for two per update here, and its queue of unused batches grew by one each update.
    ASSERT_LE(replay.requests.messages.size(), static_cast<size_t>(u + 1 + o.prefetch))
        << "update " << u;
  }
  EXPECT_GE(last + o.prefetch, replay.requests.messages.size())
      << "each batch used was asked for at most `prefetch` requests before the newest";
}

TEST(BatchSourceTest, ALateAnswerToAResentRequestIsUsedAndAnOlderOneDropped) {
  RecordingPublisher<pb::BatchRequest> requests;
  QueueSubscriber<pb::SampledBatch> batches;
  RequestOptions o;
  o.prefetch = 1;
  o.resend_after = 200ms;
  RequestingBatchSource source(Config(), &requests, &batches, o);
  EXPECT_FALSE(source.Next(250ms).has_value());  // request 1, unanswered
  EXPECT_FALSE(source.Next(250ms).has_value());  // resent as 2
  EXPECT_FALSE(source.Next(0ms).has_value());    // resent as 3: 1 is forgotten
  ASSERT_EQ(requests.messages.size(), 3u);
  batches.Push(Answer(requests.messages[0].request_id()), "replay");  // too late: dropped
  batches.Push(Answer(requests.messages[1].request_id()), "replay");  // late, still wanted
  batches.Push(Answer(requests.messages[1].request_id()), "replay");  // a duplicate: dropped
  const auto b = source.Next(5ms);
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->request_id(), requests.messages[1].request_id());
  batches.Push(Answer(requests.messages[2].request_id()), "replay");
  const auto c = source.Next(5ms);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->request_id(), requests.messages[2].request_id());
  EXPECT_FALSE(source.Next(5ms).has_value()) << "nothing else was accepted";
}

TEST(BatchSourceTest, ABatchOfAnotherSizeOrModeIsDropped) {
  RecordingPublisher<pb::BatchRequest> requests;
  QueueSubscriber<pb::SampledBatch> batches;
  RequestOptions o;
  o.prefetch = 2;
  o.resend_after = 0ms;
  RequestingBatchSource source(Config(), &requests, &batches, o);
  EXPECT_FALSE(source.Next(1ms).has_value());
  ASSERT_EQ(requests.messages.size(), 2u);
  pb::SampledBatch small = Answer(requests.messages[0].request_id());
  small.mutable_states()->RemoveLast();
  pb::SampledBatch joint = Answer(requests.messages[1].request_id());
  joint.set_batch_mode(pb::JOINT_STEPS);
  batches.Push(small, "replay");
  batches.Push(joint, "replay");
  EXPECT_FALSE(source.Next(1ms).has_value());
}

}  // namespace
}  // namespace skysep::learner
