#include "replay/rate_limiter.h"

namespace skysep::replay {

RateLimiter::RateLimiter(double spi, int64_t min_size, double error_buffer)
    : spi_(spi),
      min_size_(min_size),
      min_diff_(static_cast<double>(min_size) * spi - error_buffer),
      max_diff_(static_cast<double>(min_size) * spi + error_buffer) {}

bool RateLimiter::InsertOk(int64_t n) const {
  if (spi_ <= 0 || cancelled_) return true;
  // Below min_size nothing can be sampled yet, so inserts must go on.
  if (stats_.inserted < min_size_) return true;
  const double diff =
      static_cast<double>(stats_.inserted) * spi_ - static_cast<double>(stats_.sampled);
  return diff + static_cast<double>(n) * spi_ <= max_diff_;
}

bool RateLimiter::SampleOk(int64_t n) const {
  if (cancelled_) return true;
  if (stats_.inserted < min_size_) return false;
  if (spi_ <= 0) return true;
  const double diff =
      static_cast<double>(stats_.inserted) * spi_ - static_cast<double>(stats_.sampled);
  return diff - static_cast<double>(n) >= min_diff_;
}

bool RateLimiter::CanInsert(int64_t n) const {
  std::lock_guard<std::mutex> lock(mu_);
  return InsertOk(n);
}

bool RateLimiter::CanSample(int64_t n) const {
  std::lock_guard<std::mutex> lock(mu_);
  return SampleOk(n);
}

namespace {
// Waits (lock held by `lock`) until ok(), then commits under the same lock, so that the check
// and the count are one atomic step.
template <class Ok, class Commit>
bool Await(std::unique_lock<std::mutex>& lock, std::condition_variable& cv, const bool& cancelled,
           std::chrono::milliseconds timeout, Ok ok, Commit commit, double* wait_s,
           int64_t* waits) {
  if (!ok()) {
    ++*waits;
    const auto start = std::chrono::steady_clock::now();
    const bool got = cv.wait_for(lock, timeout, ok);
    *wait_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!got) return false;
  }
  if (cancelled) return false;
  commit();
  return true;
}
}  // namespace

bool RateLimiter::AwaitInsert(int64_t n, std::chrono::milliseconds timeout) {
  bool ok;
  {
    std::unique_lock<std::mutex> lock(mu_);
    ok = Await(
        lock, cv_, cancelled_, timeout, [&] { return InsertOk(n); }, [&] { stats_.inserted += n; },
        &stats_.insert_wait_s, &stats_.insert_waits);
  }
  cv_.notify_all();
  return ok;
}

bool RateLimiter::AwaitSample(int64_t n, std::chrono::milliseconds timeout) {
  bool ok;
  {
    std::unique_lock<std::mutex> lock(mu_);
    ok = Await(
        lock, cv_, cancelled_, timeout, [&] { return SampleOk(n); }, [&] { stats_.sampled += n; },
        &stats_.sample_wait_s, &stats_.sample_waits);
  }
  cv_.notify_all();
  return ok;
}

void RateLimiter::ForceInsert(int64_t n) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.inserted += n;
  }
  cv_.notify_all();
}

void RateLimiter::Cancel() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    cancelled_ = true;
  }
  cv_.notify_all();
}

RateLimiter::Stats RateLimiter::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

void RateLimiter::Restore(int64_t inserted, int64_t sampled) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.inserted = inserted;
    stats_.sampled = sampled;
  }
  cv_.notify_all();
}

}  // namespace skysep::replay
