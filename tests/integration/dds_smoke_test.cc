#include <chrono>

#include <gtest/gtest.h>

#include "common/dds.h"
#include "proto/status.pb.h"
#include "tests/integration/test_domains.h"

namespace skysep::dds {
namespace {

using namespace std::chrono_literals;

TEST(DdsSmokeTest, LoopbackConfigPinsToLoWithoutMulticast) {
  const std::string& xml = LoopbackConfigXml();
  EXPECT_NE(xml.find("<NetworkInterface name=\"lo\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  EXPECT_NE(xml.find("<Peer address=\"127.0.0.1\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<ParticipantIndex>auto</ParticipantIndex>"), std::string::npos);
}

TEST(DdsSmokeTest, EnvelopeWithProtobufPayloadRoundTrips) {
  Participant participant(testing::kDomainDdsSmoke, "");
  EnvelopeReader reader(participant, "skysep/test/heartbeat", TopicKind::kData, "smoke");
  EnvelopeWriter writer(participant, "skysep/test/heartbeat", TopicKind::kData, "smoke", "test-1");
  ASSERT_TRUE(writer.WaitForReaders(1, 5s));

  pb::Heartbeat hb;
  hb.set_schema_version(1);
  hb.set_role("learner");
  hb.set_uptime_s(12.5);
  writer.Write(hb, 1);
  writer.Write(hb, 1);

  std::vector<Envelope> got;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (got.size() < 2 && std::chrono::steady_clock::now() < deadline) {
    for (auto& e : reader.Take(100ms)) got.push_back(std::move(e));
  }
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].run_id, "smoke");
  EXPECT_EQ(got[0].sender, "test-1");
  EXPECT_EQ(got[0].seq, 1u);
  EXPECT_EQ(got[1].seq, 2u);
  EXPECT_EQ(got[0].schema_version, 1u);
  pb::Heartbeat back;
  ASSERT_TRUE(back.ParseFromString(got[0].payload));
  EXPECT_EQ(back.role(), "learner");
  EXPECT_DOUBLE_EQ(back.uptime_s(), 12.5);
}

TEST(DdsSmokeTest, LateReaderGetsLatestValue) {
  Participant participant(testing::kDomainDdsLateJoiner, "");
  EnvelopeWriter writer(participant, "skysep/test/latest", TopicKind::kLatest, "late", "w");
  pb::Heartbeat hb;
  for (int i = 1; i <= 3; ++i) {
    hb.set_uptime_s(i);
    writer.Write(hb, 1);
  }
  EnvelopeReader reader(participant, "skysep/test/latest", TopicKind::kLatest, "late");
  std::vector<Envelope> got;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (got.empty() && std::chrono::steady_clock::now() < deadline) got = reader.Take(100ms);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].seq, 3u);
}

TEST(DdsSmokeTest, OtherRunsPartitionIsNotSeen) {
  Participant participant(testing::kDomainDdsPartition, "");
  EnvelopeReader reader(participant, "skysep/test/p", TopicKind::kData, "run-a");
  EnvelopeWriter other(participant, "skysep/test/p", TopicKind::kData, "run-b", "w");
  EXPECT_FALSE(other.WaitForReaders(1, 500ms));
  other.Write(pb::Heartbeat(), 1);
  EXPECT_TRUE(reader.Take(300ms).empty());
}

}  // namespace
}  // namespace skysep::dds
