// Where the learner's batches come from: a BatchSource. RequestingBatchSource asks the replay
// service for them over the transport seam (requests published ahead, answers matched by
// request id). Not thread-safe.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <set>
#include <string>

#include "common/transport.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"

namespace skysep::learner {

class BatchSource {
 public:
  virtual ~BatchSource() = default;
  // A batch, or nullopt when none came within `timeout`.
  virtual std::optional<pb::SampledBatch> Next(std::chrono::milliseconds timeout) = 0;
};

struct RequestOptions {
  int prefetch = 2;  // requests outstanding: batches are sampled this many updates ahead
  // Requests are volatile: when no answer came for this long (a request or a batch lost to a
  // restart), they are sent again; zero never does (in-memory transport: nothing is lost).
  std::chrono::milliseconds resend_after{5000};
  // Data-parallel learners: this rank's share of learner.batch_size (0 = all of it) and its
  // rank, which sets its request ids (rank << 48 onwards) and the replay's sampling stream.
  int batch_size = 0;
  int rank = 0;
};

// Rank `rank`'s share of `batch_size` among `ranks`: batch_size / ranks, and one more for the
// first batch_size % ranks ranks.
int BatchShare(int batch_size, int ranks, int rank);

class RequestingBatchSource : public BatchSource {
 public:
  RequestingBatchSource(const pb::Config& config, Publisher<pb::BatchRequest>* requests,
                        Subscriber<pb::SampledBatch>* batches, RequestOptions options = {});
  // Sends no request before the replay service is matched. Keeps `prefetch` batches requested
  // or in hand, never more (memory stays flat; a batch is used at most `prefetch` updates after
  // it was sampled). Takes only answers to this learner's outstanding requests, of the mode and
  // size asked for (one answer per request); a batch nobody asked for is dropped and counted.
  std::optional<pb::SampledBatch> Next(std::chrono::milliseconds timeout) override;

 private:
  pb::LearnerConfig config_;
  std::string where_;  // "run 'R' on DDS domain D", for what it waits for
  Publisher<pb::BatchRequest>* requests_;
  Subscriber<pb::SampledBatch>* batches_;
  RequestOptions options_;
  std::set<uint64_t> outstanding_;  // requested, not answered
  std::set<uint64_t> resent_;       // unanswered when last requested again (at most prefetch)
  int64_t unsolicited_ = 0;
  int batch_size_;
  uint64_t next_id_;
  std::chrono::steady_clock::time_point last_answer_ = std::chrono::steady_clock::now();
  const std::chrono::steady_clock::time_point created_ = std::chrono::steady_clock::now();
  bool warned_unmatched_ = false;
  std::deque<pb::SampledBatch> ready_;
};

}  // namespace skysep::learner
