// The learner group's store over a bus (learner/bus_store.h), ranks as threads sharing two
// topics: every operation from a rank other than 0 equals the same on rank 0's keys, a resend
// applies once, a store whose rank 0 never answers fails within its timeout, and a Gloo group
// refuses a rank that two processes claim.
#include "learner/bus_store.h"

#include <future>
#include <thread>

#include <gtest/gtest.h>

#include "common/error.h"
#include "learner/gloo_group.h"
#include "tests/testing/store_bus.h"

namespace skysep::learner {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<uint8_t>;

Bytes B(const std::string& s) { return {s.begin(), s.end()}; }

TEST(BusStoreTest, EveryOperationOfAnotherRankActsOnRankZerosKeys) {
  testing::StoreBus bus;
  auto zero = bus.Store(0, 2);
  auto one = bus.Store(1, 2);
  one->set("a", B("alpha"));
  EXPECT_EQ(zero->get("a"), B("alpha"));
  zero->set("b", B("beta"));
  EXPECT_EQ(one->get("b"), B("beta"));
  EXPECT_TRUE(one->check({"a", "b"}));
  EXPECT_FALSE(one->check({"a", "c"}));
  EXPECT_EQ(one->add("n", 2), 2);
  EXPECT_EQ(zero->add("n", 3), 5);
  EXPECT_EQ(one->add("n", 0), 5);
  EXPECT_EQ(one->getNumKeys(), 3);
  // compareSet: swapped when the value is the expected one, else the current value.
  EXPECT_EQ(one->compareSet("a", B("alpha"), B("gamma")), B("gamma"));
  EXPECT_EQ(one->compareSet("a", B("alpha"), B("delta")), B("gamma"));
  EXPECT_EQ(zero->get("a"), B("gamma"));
  EXPECT_TRUE(one->deleteKey("a"));
  EXPECT_FALSE(one->deleteKey("a"));
  EXPECT_FALSE(zero->check({"a"}));
  // A blocking get on rank 1 returns once rank 0 sets the key.
  auto later = std::async(std::launch::async, [&] {
    std::this_thread::sleep_for(200ms);
    zero->set("late", B("x"));
  });
  EXPECT_EQ(one->get("late"), B("x"));
  later.get();
  // And a wait on rank 0 returns once rank 1 sets it.
  auto from_one = std::async(std::launch::async, [&] { one->set("late2", B("y")); });
  zero->wait({"late2"}, 5s);
  from_one.get();
  EXPECT_GT(zero->served(), 10);
}

TEST(BusStoreTest, AResentRequestIsAppliedOnce) {
  testing::StoreBus bus;
  int replies = 0;
  bus.replies.drop = [&](const pb::StoreReply&) {
    return replies++ == 0;
  };  // the first answer is lost
  auto zero = bus.Store(0, 2);
  auto one = bus.Store(1, 2);
  EXPECT_EQ(one->add("n", 1), 1);  // answered on the resend, from rank 0's record
  EXPECT_EQ(bus.replies.dropped(), 1);
  EXPECT_GE(bus.requests.published(), 2);
  EXPECT_EQ(zero->add("n", 0), 1);
}

TEST(BusStoreTest, WithoutRankZeroAnOperationFailsWithinTheTimeout) {
  testing::StoreBus bus;
  auto one = bus.Store(1, 2, 1500ms);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    one->set("a", B("x"));
    FAIL() << "a set without rank 0 returned";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("rank 0's store did not answer a set of 'a'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
  try {
    one->wait({"k"}, 300ms);
    FAIL() << "a wait without rank 0 returned";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("'k'"), std::string::npos) << e.what();
  }
}

TEST(BusStoreTest, AGlooGroupFormsOverItAndARankClaimedTwiceIsRefused) {
  {
    testing::StoreBus bus;
    auto s0 = bus.Store(0, 2), s1 = bus.Store(1, 2);
    auto one = std::async(std::launch::async, [&] {
      return std::make_unique<GlooGroup>(testing::RankOfTwo(1, 20s), s1);
    });
    GlooGroup zero(testing::RankOfTwo(0, 20s), s0);
    auto g1 = one.get();
    auto t = torch::ones({3});
    auto other = std::async(std::launch::async, [&] {
      auto u = torch::full({3}, 2.f);
      g1->AllReduceSum(u);
      return u;
    });
    zero.AllReduceSum(t);
    EXPECT_TRUE(torch::equal(t, torch::full({3}, 3.f)));
    EXPECT_TRUE(torch::equal(other.get(), torch::full({3}, 3.f)));
  }
  // A second process claiming rank 1: it is refused at once, naming the first; rank 0 then
  // refuses the group (rank 1 claimed twice) rather than train with it.
  testing::StoreBus bus;
  auto s0 = bus.Store(0, 2), s1 = bus.Store(1, 2), impostor = bus.Store(1, 2);
  auto first = std::async(std::launch::async, [&] {
    return std::make_unique<GlooGroup>(testing::RankOfTwo(1, 5s), s1);
  });
  while (!s0->check({"skysep/rank/1/who"})) std::this_thread::sleep_for(10ms);
  try {
    GlooGroup again(testing::RankOfTwo(1, 5s), impostor);
    FAIL() << "a second rank 1 joined";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("another process already joined this run as rank 1 (pid"),
              std::string::npos)
        << e.what();
  }
  try {
    GlooGroup zero(testing::RankOfTwo(0, 5s), s0);
    FAIL() << "rank 0 trained with a rank claimed twice";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rank 1 was claimed 2 times"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(first.get(), Error);
}

}  // namespace
}  // namespace skysep::learner
