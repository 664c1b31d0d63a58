// Keeps the ratio of samples to inserts near a target, as Reverb's RateLimiter does, so that the
// update-to-data ratio holds however many actors run.
//
// With SPI = samples_per_insert, diff = inserts * SPI - samples (in agent transitions):
// - sampling waits while fewer than min_size transitions were inserted, or while
//   diff - samples_wanted < min_diff = min_size * SPI - error_buffer;
// - inserting waits while diff + inserts_wanted * SPI > max_diff = min_size * SPI + error_buffer.
// SPI = 0 means unthrottled: inserts never wait; samples wait only for min_size.
// Thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace skysep::replay {

class RateLimiter {
 public:
  RateLimiter(double samples_per_insert, int64_t min_size, double error_buffer);

  // Non-blocking checks.
  bool CanInsert(int64_t n) const;
  bool CanSample(int64_t n) const;

  // Wait until allowed (or `timeout` passes, then return false without counting), then count.
  bool AwaitInsert(int64_t n, std::chrono::milliseconds timeout);
  bool AwaitSample(int64_t n, std::chrono::milliseconds timeout);

  // Counts an insert that already happened (the actors were told to wait, but records sent
  // before they heard it still arrive); never waits.
  void ForceInsert(int64_t n);

  // Continues from a saved table's counts (replay checkpoint), so that the ratio holds across a
  // restart instead of letting the learner sample the restored table all at once.
  void Restore(int64_t inserted, int64_t sampled);

  // Wakes every waiter with false (shutdown).
  void Cancel();

  struct Stats {
    int64_t inserted = 0, sampled = 0;
    double insert_wait_s = 0, sample_wait_s = 0;  // total time spent blocked
    int64_t insert_waits = 0, sample_waits = 0;   // calls that had to wait
  };
  Stats stats() const;

 private:
  bool InsertOk(int64_t n) const;
  bool SampleOk(int64_t n) const;
  double spi_;
  int64_t min_size_;
  double min_diff_, max_diff_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool cancelled_ = false;
  Stats stats_;
};

}  // namespace skysep::replay
