// The replay service's core, transport-free: validated inserts of step records, uniform
// samples, a rate limiter between them, and its status. The `skysep replay` program wires it
// to DDS; tests drive it directly. Thread-safe.
#pragma once

#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include "common/sim/rng.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"
#include "replay/rate_limiter.h"
#include "replay/scene_buffer.h"
#include "common/wire_checks.h"

namespace skysep::replay {

class ReplayService {
 public:
  // `samples_per_insert`: the rate limiter's target, samples per inserted transition; 0 leaves
  // the actors unthrottled (the in-process trainer, whose fixed order sets the ratio). The
  // replay process passes EffectiveSamplesPerInsert(config); replay.samples_per_insert is not
  // read here.
  ReplayService(const pb::ReplayConfig& config, const wire::RecordLimits& limits, uint64_t seed,
                double samples_per_insert);

  // Stores every valid record of `batch` (invalid ones are dropped and counted, never fatal).
  // Waits up to `timeout` while the rate limiter holds the actors back; returns the number of
  // records stored, or -1 when it timed out storing nothing.
  int Insert(const pb::StepBatch& batch, std::chrono::milliseconds timeout);
  // Stores at once, whatever the rate limiter says (it still counts): for records that were
  // already on their way when the actors were told to wait. Returns the number stored.
  int InsertNow(const pb::StepBatch& batch);
  // Whether the actors may send a step of `transitions` agent transitions now.
  bool Accepting(int64_t transitions) const { return limiter_.CanInsert(transitions); }

  // A uniform sample; waits up to `timeout` for min_size and for the rate limiter. nullopt on
  // timeout (or before any transition exists).
  // `stream` picks the generator (a data-parallel learner's rank; 0, the service's own, for
  // one learner): each stream's draws depend only on its own requests.
  std::optional<pb::SampledBatch> Sample(pb::BatchMode mode, int count,
                                         std::chrono::milliseconds timeout, uint32_t stream = 0);

  // Rates cover the time since the previous Status() call.
  pb::ReplayStatus Status() const;
  // Agent transitions held and sampleable (does not touch the status rate window).
  int64_t Transitions() const;
  // Agent transitions inserted since this service started (a restored table's not counted), as
  // the rate limiter counts them.
  int64_t InsertedTransitions() const { return limiter_.stats().inserted - restored_inserted_; }
  // Writes the table, the rate limiter's counts and the sampling RNG to `path` (atomically), and
  // reads them back. Restore throws Error(kNotFound / kCorrupt / kInvalidArgument) naming the
  // file and leaves the service unchanged; it returns the agent transitions restored. Restore
  // before the first insert.
  void Save(const std::string& path) const;
  int64_t Restore(const std::string& path);
  // The sampling RNG (the single-process trainer's checkpoints hold it).
  sim::Rng::State rng_state() const {
    std::lock_guard<std::mutex> lock(mu_);
    return rng_.GetState();
  }
  void set_rng_state(const sim::Rng::State& s) {
    std::lock_guard<std::mutex> lock(mu_);
    rng_.SetState(s);
  }
  // Releases every waiter (shutdown).
  void Cancel() { limiter_.Cancel(); }

 private:
  int Store(const pb::StepBatch& batch);
  void Fill(int64_t slot, pb::StepRecord* state, pb::StepRecord* next) const;

  wire::RecordLimits limits_;
  int64_t min_size_transitions_;
  double samples_per_insert_;
  RateLimiter limiter_;
  mutable std::mutex mu_;
  SceneBuffer buffer_;
  sim::Rng rng_;
  uint64_t seed_;
  std::map<uint32_t, sim::Rng> streams_;  // stream > 0, made on first use
  sim::Rng* Stream(uint32_t stream);
  int64_t dropped_ = 0;
  int64_t restored_inserted_ = 0;
  mutable int64_t last_inserted_ = 0, last_sampled_ = 0;
  mutable std::chrono::steady_clock::time_point last_status_ = std::chrono::steady_clock::now();
};

}  // namespace skysep::replay
