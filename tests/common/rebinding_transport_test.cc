#include "common/rebinding_transport.h"

#include <chrono>
#include <string>
#include <thread>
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

// The bus's acknowledgements do not drop what is kept: a match that discovery lost and found
// again counts as acknowledged what the lost match swallowed (lease_stopped_test lost step
// messages so: the replay had accepted through 919, 920 and 921 were dropped from the kept set
// on the new match's acknowledgement, and only 922 was sent again). Only the reader's own
// word, Acknowledge, does.
TEST(RebindingPublisherTest, KeepsWhatTheReaderHasNotAcknowledgedWhateverTheBusSays) {
  FakeBusPublisher bus;
  RebindingPublisher<std::string> pub(
      true, [](const std::string&) {}, [] { return false; });
  pub.Bind(&bus);
  EXPECT_EQ(pub.unacknowledged_for(), std::chrono::steady_clock::duration::zero());
  bus.acked = false;
  pub.Publish("a");
  bus.readers = 0;  // lost: "every matched reader acknowledged" holds vacuously
  bus.acked = true;
  pub.Publish("b");
  bus.readers = 1;  // found again: the new match acknowledges all
  pub.Publish("c");
  EXPECT_EQ(pub.kept(), 3u) << "a, b and c: the reader has acknowledged none";
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_GE(pub.unacknowledged_for(), std::chrono::milliseconds(5));
  pub.Acknowledge(1);
  EXPECT_EQ(pub.kept(), 2u);
  EXPECT_EQ(pub.first_kept_sequence(), 2u);
  EXPECT_EQ(pub.PublishKept(/*accepted_through=*/1), 2u);
  EXPECT_EQ(bus.sent, (std::vector<std::string>{"a", "b", "c", "b", "c"}));
  pub.Acknowledge(bus.last_sequence());
  EXPECT_EQ(pub.kept(), 0u);
  EXPECT_EQ(pub.unacknowledged_for(), std::chrono::steady_clock::duration::zero());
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
  pub.Publish("a");
  pub.Acknowledge(1);  // the reader accepted a
  pub.Publish("b");
  pub.Publish("c");
  EXPECT_EQ(pub.kept(), 2u) << "b and c: not acknowledged";
  old_bus.refuse = true;
  pub.Publish("d");  // refused: a rejoin sends b, c and d on the new bus
  ASSERT_EQ(reasons.size(), 1u);
  EXPECT_NE(reasons[0].find("Timeout"), std::string::npos);
  EXPECT_EQ(old_bus.sent, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(new_bus.sent, (std::vector<std::string>{"b", "c", "d"}))
      << "every message the reader had not acknowledged, oldest first, once";
  pub.Publish("e");
  EXPECT_EQ(new_bus.sent.back(), "e");
  EXPECT_EQ(pub.kept(), 4u);
  pub.Acknowledge(3);  // numbered on the new bus: b, c, d are 1, 2, 3
  EXPECT_EQ(pub.kept(), 1u) << "e alone is not acknowledged";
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
  RebindingPublisher<std::string> pub(
      false, [&](const std::string&) { ++calls; }, [] { return true; });
  pub.Bind(&bus);
  EXPECT_THROW(pub.Publish("a"), Error);
  EXPECT_EQ(calls, 0);
}

}  // namespace
}  // namespace skysep
