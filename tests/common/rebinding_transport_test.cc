#include "common/rebinding_transport.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace skysep {
namespace {

// A bus publisher that records, refuses while `refuse` is set, and acknowledges on demand.
struct FakeBusPublisher : Publisher<std::string> {
  void Publish(const std::string& m) override {
    ++seq;  // as the DDS writer: a refused write used its number
    if (refuse) throw Error(ErrorCode::kUnavailable, "write: Timeout");
    sent.push_back(m);
  }
  bool WaitForAcks(std::chrono::milliseconds) override { return acked; }
  bool WaitForReaders(int count, std::chrono::milliseconds) override { return readers >= count; }
  uint64_t last_sequence() const override { return seq; }
  uint64_t seq = 0;
  std::vector<std::string> sent;
  bool refuse = false;
  bool acked = true;  // as DDS: true when no reader is matched
  int readers = 1;
};

// While discovery has lost the reader, "every matched reader acknowledged" is vacuously true:
// what was published then (and just before) stays kept for the resend (lease_stopped_test lost
// one step message so: the replay had accepted through 924, message 925 was dropped from the
// kept set while no reader was matched, and only 926 was sent again).
TEST(RebindingPublisherTest, KeepsWhatWasSentWhileNoReaderIsMatched) {
  FakeBusPublisher bus;
  RebindingPublisher<std::string> pub(true, [](const std::string&) {}, [] { return false; });
  pub.Bind(&bus);
  bus.acked = false;
  pub.Publish("a");  // unacknowledged
  bus.readers = 0;
  bus.acked = true;  // vacuous
  pub.Publish("b");
  pub.Publish("c");
  EXPECT_EQ(pub.kept(), 3u) << "a, b and c: no reader has acknowledged them";
  EXPECT_EQ(pub.PublishKept(/*accepted_through=*/0), 3u);
  EXPECT_EQ(bus.sent, (std::vector<std::string>{"a", "b", "c", "a", "b", "c"}));
  bus.readers = 1;
  pub.Publish("d");  // the reader is back and has acknowledged everything before d
  EXPECT_EQ(pub.kept(), 1u);
}

TEST(RebindingPublisherTest, SendsAgainOnTheNewBusWhatTheOldOneDidNotAcknowledge) {
  FakeBusPublisher old_bus, new_bus;
  RebindingPublisher<std::string>* self = nullptr;
  std::vector<std::string> reasons;
  RebindingPublisher<std::string> pub(
      /*keep=*/true,
      [&](const std::string& why) {
        reasons.push_back(why);
        self->Bind(&new_bus);
        self->PublishKept(/*accepted_through=*/0);
      },
      [] { return false; });
  self = &pub;
  pub.Bind(&old_bus);
  pub.Publish("a");  // acknowledged before the next one: not kept
  old_bus.acked = false;
  pub.Publish("b");
  pub.Publish("c");
  EXPECT_EQ(pub.kept(), 3u) << "a, b and c: none acknowledged since a was published";
  old_bus.refuse = true;
  pub.Publish("d");  // refused: a rejoin sends b, c and d on the new bus
  ASSERT_EQ(reasons.size(), 1u);
  EXPECT_NE(reasons[0].find("Timeout"), std::string::npos);
  EXPECT_EQ(old_bus.sent, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(new_bus.sent, (std::vector<std::string>{"a", "b", "c", "d"}))
      << "every message the old bus's readers had not acknowledged, oldest first, once";
  pub.Publish("e");
  EXPECT_EQ(new_bus.sent.back(), "e");
  EXPECT_EQ(pub.kept(), 1u) << "the new bus acknowledged the rest";
}

TEST(RebindingPublisherTest, SendsAgainOnlyWhatCameAfterTheReadersLastAccepted) {
  FakeBusPublisher old_bus, new_bus;
  RebindingPublisher<std::string>* self = nullptr;
  size_t again = 0;
  RebindingPublisher<std::string> pub(
      true,
      [&](const std::string&) {
        self->Bind(&new_bus);
        again = self->PublishKept(/*accepted_through=*/2);  // the reader had a and b
      },
      [] { return false; });
  self = &pub;
  pub.Bind(&old_bus);
  old_bus.acked = false;
  for (const char* m : {"a", "b", "c"}) pub.Publish(m);  // numbers 1, 2, 3
  old_bus.refuse = true;
  pub.Publish("d");  // number 4, refused
  EXPECT_EQ(again, 2u);
  EXPECT_EQ(new_bus.sent, (std::vector<std::string>{"c", "d"}));
}

TEST(RebindingPublisherTest, WithoutKeepingItRetriesTheRefusedMessageOnly) {
  FakeBusPublisher old_bus, new_bus;
  RebindingPublisher<std::string>* self = nullptr;
  RebindingPublisher<std::string> pub(
      /*keep=*/false, [&](const std::string&) { self->Bind(&new_bus); }, [] { return false; });
  self = &pub;
  pub.Bind(&old_bus);
  old_bus.acked = false;
  pub.Publish("a");
  old_bus.refuse = true;
  pub.Publish("b");
  EXPECT_EQ(old_bus.sent, (std::vector<std::string>{"a"}));
  EXPECT_EQ(new_bus.sent, (std::vector<std::string>{"b"}));
  EXPECT_EQ(pub.kept(), 0u);
}

TEST(RebindingPublisherTest, AStoppedProcessGetsTheRefusal) {
  FakeBusPublisher bus;
  bus.refuse = true;
  int calls = 0;
  RebindingPublisher<std::string> pub(false, [&](const std::string&) { ++calls; }, [] { return true; });
  pub.Bind(&bus);
  EXPECT_THROW(pub.Publish("a"), Error);
  EXPECT_EQ(calls, 0);
}

}  // namespace
}  // namespace skysep
