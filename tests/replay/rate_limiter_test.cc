#include "replay/rate_limiter.h"

#include <thread>

#include <gtest/gtest.h>

namespace skysep::replay {
namespace {

using namespace std::chrono_literals;

TEST(RateLimiterTest, SamplingWaitsForMinSize) {
  RateLimiter r(/*spi=*/1.0, /*min_size=*/100, /*error_buffer=*/10);
  EXPECT_FALSE(r.CanSample(1));
  EXPECT_TRUE(r.AwaitInsert(99, 0ms));
  EXPECT_FALSE(r.CanSample(1));
  EXPECT_FALSE(r.AwaitSample(1, 5ms)) << "times out and counts nothing";
  EXPECT_EQ(r.stats().sampled, 0);
  EXPECT_TRUE(r.AwaitInsert(1, 0ms));
  EXPECT_TRUE(r.CanSample(1));
}

TEST(RateLimiterTest, InsertBlocksWhenLearnerLags) {
  // SPI 2: after 100 inserts (diff 200) the buffer of 10 allows diff up to 210.
  RateLimiter r(2.0, 100, 10);
  ASSERT_TRUE(r.AwaitInsert(100, 0ms));
  EXPECT_TRUE(r.CanInsert(5));   // diff 210
  EXPECT_FALSE(r.CanInsert(6));  // diff 212
  EXPECT_TRUE(r.AwaitInsert(5, 0ms));
  EXPECT_FALSE(r.AwaitInsert(1, 5ms));
  EXPECT_EQ(r.stats().insert_waits, 1);
  EXPECT_TRUE(r.AwaitSample(20, 0ms));  // diff 190: room again
  EXPECT_TRUE(r.CanInsert(10));
}

TEST(RateLimiterTest, SampleBlocksWhenLearnerIsAhead) {
  RateLimiter r(1.0, 100, 10);
  ASSERT_TRUE(r.AwaitInsert(100, 0ms));  // diff 100, min_diff 90
  EXPECT_TRUE(r.AwaitSample(10, 0ms));   // diff 90
  EXPECT_FALSE(r.CanSample(1));
  EXPECT_TRUE(r.AwaitInsert(5, 0ms));
  EXPECT_TRUE(r.CanSample(5));
  EXPECT_FALSE(r.CanSample(6));
}

TEST(RateLimiterTest, WaitingSamplerWakesOnInsert) {
  RateLimiter r(1.0, 10, 0);
  std::thread producer([&] {
    std::this_thread::sleep_for(20ms);
    r.AwaitInsert(10, 1000ms);
  });
  EXPECT_TRUE(r.AwaitSample(0, 2000ms));
  producer.join();
  EXPECT_GT(r.stats().sample_wait_s, 0.0);
}

TEST(RateLimiterTest, HoldsTheRatioUnderConcurrentLoad) {
  RateLimiter r(0.5, 100, 50);
  std::atomic<bool> stop{false};
  std::thread actor([&] {
    while (!stop) r.AwaitInsert(10, 10ms);
  });
  for (int k = 0; k < 200; ++k) ASSERT_TRUE(r.AwaitSample(5, 1000ms));
  stop = true;
  r.Cancel();
  actor.join();
  const auto s = r.stats();
  const double diff = s.inserted * 0.5 - s.sampled;
  EXPECT_LE(diff, 100 * 0.5 + 50 + 1e-9);
  EXPECT_GE(diff, 100 * 0.5 - 50 - 5);
}

TEST(RateLimiterTest, ZeroRatioIsUnthrottled) {
  RateLimiter r(0.0, 10, 0);
  EXPECT_TRUE(r.AwaitInsert(1000000, 0ms));
  EXPECT_TRUE(r.AwaitSample(1000000000, 0ms));
}

TEST(RateLimiterTest, CancelReleasesWaiters) {
  RateLimiter r(1.0, 10, 0);
  std::thread t([&] { EXPECT_FALSE(r.AwaitSample(1, 5000ms)); });
  std::this_thread::sleep_for(10ms);
  r.Cancel();
  t.join();
}

}  // namespace
}  // namespace skysep::replay
