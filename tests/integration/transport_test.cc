#include <algorithm>
#include <chrono>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds_transport.h"
#include "proto/wire.pb.h"
#include "tests/integration/test_domains.h"

namespace skysep::dds {
namespace {

using namespace std::chrono_literals;

template <class M>
std::vector<Received<M>> TakeUntil(DdsSubscriber<M>& sub, size_t want, int64_t dropped_want = 0) {
  std::vector<Received<M>> got;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while ((got.size() < want || sub.stats().dropped() < dropped_want) &&
         std::chrono::steady_clock::now() < deadline) {
    for (auto& r : sub.Take(50ms)) got.push_back(std::move(r));
  }
  return got;
}

TEST(TransportTest, TypedRoundTripOnLoopback) {
  Participant p(testing::kDomainTransportRoundTrip, "");
  DdsSubscriber<pb::EpisodeReport> sub(p, "skysep/test/episodes", TopicKind::kData, "run");
  DdsPublisher<pb::EpisodeReport> pub(p, "skysep/test/episodes", TopicKind::kData, "run",
                                      "actor-3");
  ASSERT_TRUE(pub.writer().WaitForReaders(1, 5s));
  pb::EpisodeReport m;
  m.set_actor_id(3);
  m.set_reward(-12.5);
  pub.Publish(m);
  const auto got = TakeUntil(sub, 1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].sender, "actor-3");
  EXPECT_EQ(got[0].seq, 1u);
  EXPECT_EQ(got[0].message.actor_id(), 3u);
  EXPECT_DOUBLE_EQ(got[0].message.reward(), -12.5);
  EXPECT_EQ(sub.stats().accepted, 1);
  EXPECT_EQ(sub.stats().dropped(), 0);
}

TEST(TransportTest, BadMessagesAreDroppedAndCountedNeverFatal) {
  Participant p(testing::kDomainTransportDrops, "");
  TopicLimits limits;
  limits.max_payload_bytes = 1000;
  DdsSubscriber<pb::EpisodeReport> sub(p, "skysep/test/drops", TopicKind::kData, "run", limits,
                                       [](const pb::EpisodeReport& m, std::string_view) {
                                         return m.reward() > 0 ? "reward must be <= 0" : "";
                                       });
  DdsPublisher<pb::EpisodeReport> good(p, "skysep/test/drops", TopicKind::kData, "run", "good");
  // Same partition, but the envelope names another run (a misconfigured or hostile sender).
  EnvelopeWriter foreign(p, "skysep/test/drops", TopicKind::kData, "run", "foreign", "other-run");
  EnvelopeWriter raw(p, "skysep/test/drops", TopicKind::kData, "run", "raw");
  ASSERT_TRUE(good.writer().WaitForReaders(1, 5s));
  ASSERT_TRUE(raw.WaitForReaders(1, 5s));
  ASSERT_TRUE(foreign.WaitForReaders(1, 5s));

  pb::EpisodeReport m;
  m.set_reward(-1);
  foreign.Write(m, 1);
  raw.WriteBytes("\xff\xff\xff garbage", 1);  // malformed
  raw.Write(m, 7);                            // unknown schema version
  raw.WriteBytes(std::string(5000, 'x'), 1);  // oversized
  pb::EpisodeReport bad;
  bad.set_reward(3);
  good.Publish(bad);                 // fails the content check
  good.Publish(m);                   // seq 2
  good.writer().AdvanceSequence(3);  // seq 3..5 "lost"
  good.Publish(m);                   // seq 6
  good.writer().RewindSequence(2);
  good.Publish(m);  // seq 5 again: a duplicate
  good.Publish(m);  // seq 6 again
  good.Publish(m);  // seq 7
  const auto got = TakeUntil(sub, 3, 7);
  EXPECT_EQ(got.size(), 3u);
  const ReceiveStats& s = sub.stats();
  EXPECT_EQ(s.foreign_run, 1);
  EXPECT_EQ(s.malformed, 1);
  EXPECT_EQ(s.bad_version, 1);
  EXPECT_EQ(s.oversized, 1);
  EXPECT_EQ(s.invalid, 1);
  EXPECT_EQ(s.gaps, 3);
  EXPECT_EQ(s.duplicates, 2);
  EXPECT_EQ(s.accepted, 3);
  const SenderStats& g = sub.senders().at("good");
  EXPECT_EQ(g.messages, 3);  // seq 2, 6, 7: seq 1 failed the content check before counting
  EXPECT_EQ(g.gaps, 3);
  EXPECT_EQ(g.duplicates, 2);
}

// A second writer under a real sender's name, with a sequence number far ahead, neither makes
// the real writer's messages duplicates nor is itself accepted when its content is invalid.
TEST(TransportTest, AForgedWriterCannotPoisonTheRealSendersSequence) {
  Participant p(testing::kDomainTransportForgery, "");
  DdsSubscriber<pb::EpisodeReport> sub(p, "skysep/test/forgery", TopicKind::kData, "run", {},
                                       [](const pb::EpisodeReport& m, std::string_view) {
                                         return m.reward() > 0 ? "reward must be <= 0" : "";
                                       });
  DdsPublisher<pb::EpisodeReport> real(p, "skysep/test/forgery", TopicKind::kData, "run",
                                       "actor-0");
  EnvelopeWriter forged(p, "skysep/test/forgery", TopicKind::kData, "run", "actor-0");
  ASSERT_TRUE(real.writer().WaitForReaders(1, 5s));
  ASSERT_TRUE(forged.WaitForReaders(1, 5s));
  pb::EpisodeReport m;
  m.set_reward(-1);
  real.Publish(m);  // seq 1
  pb::EpisodeReport garbage;
  garbage.set_reward(5);
  forged.AdvanceSequence(~uint64_t{0} - 3);
  forged.Write(garbage, 1);                     // seq 2^64-3, invalid: never counted
  forged.Write(m, 1);                           // seq 2^64-2, valid: its own writer's
  for (int i = 0; i < 5; ++i) real.Publish(m);  // seq 2..6
  const auto got = TakeUntil(sub, 7, 1);
  const ReceiveStats& s = sub.stats();
  EXPECT_EQ(s.accepted, 7);
  EXPECT_EQ(s.invalid, 1);
  EXPECT_EQ(s.duplicates, 0);
  EXPECT_EQ(s.gaps, 0);
  ASSERT_EQ(got.size(), 7u);
  std::map<uint64_t, int> per_writer;
  for (const auto& r : got) ++per_writer[r.writer];
  ASSERT_EQ(per_writer.size(), 2u);
  std::vector<int> counts;
  for (const auto& [w, n] : per_writer) counts.push_back(n);
  std::sort(counts.begin(), counts.end());
  EXPECT_EQ(counts, (std::vector<int>{1, 6}));
}

}  // namespace
}  // namespace skysep::dds
