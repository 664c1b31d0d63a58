#include "learner/batch_source.h"

#include <fmt/format.h>

#include "common/config.h"
#include "common/log.h"

namespace skysep::learner {
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

int BatchShare(int batch_size, int ranks, int rank) {
  return batch_size / ranks + (rank < batch_size % ranks ? 1 : 0);
}

namespace {
constexpr int kRankIdShift = 48;
}  // namespace

RequestingBatchSource::RequestingBatchSource(const pb::Config& config,
                                             Publisher<pb::BatchRequest>* requests,
                                             Subscriber<pb::SampledBatch>* batches,
                                             RequestOptions options)
    : config_(config.learner()),
      where_(fmt::format("run '{}' on DDS domain {}", config.run().run_id(),
                         DomainId(config.transport(), config.run().run_id()))),
      requests_(requests),
      batches_(batches),
      options_(options),
      batch_size_(options.batch_size > 0 ? options.batch_size : config.learner().batch_size()),
      next_id_(static_cast<uint64_t>(options.rank) << kRankIdShift) {}

std::optional<pb::SampledBatch> RequestingBatchSource::Next(std::chrono::milliseconds timeout) {
  auto logger = log::Get("learner");
  if (!requests_->WaitForReaders(1, timeout)) {
    if (!warned_unmatched_ && Clock::now() - created_ > 10s) {
      warned_unmatched_ = true;
      logger->warn("no replay service has matched after 10 s; is one running for {}?", where_);
    }
    return std::nullopt;
  }
  if (options_.resend_after.count() > 0 && !outstanding_.empty() &&
      Clock::now() - last_answer_ > options_.resend_after) {
    logger->warn("no batch for {} ms; requesting again", options_.resend_after.count());
    // A late answer to the last unanswered requests is still taken; older ones are dropped.
    resent_ = std::move(outstanding_);
    outstanding_.clear();
    last_answer_ = Clock::now();
  }
  // Batches taken but not yet used count as prefetched: requesting past them would queue one
  // more batch each time two answers come in one take, without bound.
  while (static_cast<int>(outstanding_.size() + ready_.size()) < options_.prefetch) {
    pb::BatchRequest r;
    r.set_request_id(++next_id_);
    r.set_batch_mode(config_.batch_mode());
    r.set_batch_size(batch_size_);
    r.set_stream(static_cast<uint32_t>(options_.rank));
    outstanding_.insert(r.request_id());
    requests_->Publish(r);
    logger->debug("requested batch {}", r.request_id());
  }
  const auto deadline = Clock::now() + timeout;
  do {
    // With a batch in hand, only what has already come is taken.
    const auto left = ready_.empty()
                          ? std::max(0ms, std::chrono::duration_cast<std::chrono::milliseconds>(
                                              deadline - Clock::now()))
                          : 0ms;
    for (auto& b : batches_->Take(left)) {
      const pb::SampledBatch& m = b.message;
      const bool asked =
          outstanding_.erase(m.request_id()) == 1 || resent_.erase(m.request_id()) == 1;
      if (!asked || m.batch_mode() != config_.batch_mode() || m.states_size() != batch_size_) {
        if (unsolicited_++ == 0) {
          logger->warn(
              "dropped a batch from '{}' that answers no request of this learner "
              "(request {}, {} transitions, mode {}); further ones are only counted",
              b.sender, m.request_id(), m.states_size(), m.batch_mode());
        }
        continue;
      }
      ready_.push_back(std::move(b.message));
      last_answer_ = Clock::now();
    }
  } while (ready_.empty() && Clock::now() < deadline);
  if (ready_.empty()) return std::nullopt;
  pb::SampledBatch b = std::move(ready_.front());
  ready_.pop_front();
  return b;
}

}  // namespace skysep::learner
