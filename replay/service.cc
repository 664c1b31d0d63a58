#include "replay/service.h"

#include <cstring>

#include "common/error.h"
#include "common/log.h"
#include "replay/table_file.h"

namespace skysep::replay {

ReplayService::ReplayService(const pb::ReplayConfig& c, const wire::RecordLimits& limits,
                             uint64_t seed, double samples_per_insert)
    : limits_(limits),
      min_size_transitions_(c.min_size_transitions()),
      samples_per_insert_(samples_per_insert),
      limiter_(samples_per_insert, c.min_size_transitions(), c.error_buffer()),
      buffer_(c.capacity_transitions(), limits.num_aircraft, limits.min_aircraft),
      rng_(seed),
      seed_(seed) {}

sim::Rng* ReplayService::Stream(uint32_t stream) {
  if (stream == 0) return &rng_;
  auto it = streams_.find(stream);
  if (it == streams_.end()) {
    it = streams_.emplace(stream, sim::Rng(seed_ ^ (0x9E3779B97F4A7C15ULL * stream))).first;
  }
  return &it->second;
}

int ReplayService::Insert(const pb::StepBatch& batch, std::chrono::milliseconds timeout) {
  // Transitions this batch adds: records with actions, N aircraft each.
  int64_t transitions = 0;
  for (const auto& r : batch.records()) transitions += r.action_size() > 0 ? r.num_aircraft() : 0;
  if (!limiter_.AwaitInsert(transitions, timeout)) return -1;
  return Store(batch);
}

int ReplayService::InsertNow(const pb::StepBatch& batch) {
  int64_t transitions = 0;
  for (const auto& r : batch.records()) transitions += r.action_size() > 0 ? r.num_aircraft() : 0;
  limiter_.ForceInsert(transitions);
  return Store(batch);
}

int ReplayService::Store(const pb::StepBatch& batch) {
  std::lock_guard<std::mutex> lock(mu_);
  int stored = 0;
  for (const auto& r : batch.records()) {
    const std::string why = wire::CheckStepRecord(r, limits_);
    if (!why.empty()) {
      if (dropped_++ == 0) {
        log::Get("replay")->warn(
            "dropped a step record (actor {}, env {}): {}; further bad "
            "records are only counted",
            r.actor_id(), r.env_id(), why);
      }
      continue;
    }
    stored += buffer_.Insert(wire::ViewOf(r)) ? 1 : 0;
  }
  return stored;
}

void ReplayService::Fill(int64_t slot, pb::StepRecord* s, pb::StepRecord* next) const {
  // The table stores the wire layout: floats are copied as they are.
  const int n = buffer_.RecordAircraft(slot);
  const auto state = buffer_.State(slot);
  const auto next_state = buffer_.NextState(slot);
  s->set_num_aircraft(n);
  s->set_policy_version(buffer_.PolicyVersion(slot));
  s->mutable_state()->Add(state.begin(), state.end());
  const auto a = buffer_.Action(slot);
  const auto r = buffer_.Reward(slot);
  s->mutable_action()->Add(a.begin(), a.end());
  s->mutable_reward()->Add(r.begin(), r.end());
  next->set_num_aircraft(n);
  next->mutable_state()->Add(next_state.begin(), next_state.end());
}

std::optional<pb::SampledBatch> ReplayService::Sample(pb::BatchMode mode, int count,
                                                      std::chrono::milliseconds timeout,
                                                      uint32_t stream) {
  const int64_t transitions =
      mode == pb::JOINT_STEPS ? int64_t{count} * limits_.num_aircraft : int64_t{count};
  if (!limiter_.AwaitSample(transitions, timeout)) return std::nullopt;
  std::lock_guard<std::mutex> lock(mu_);
  sim::Rng* rng = Stream(stream);
  const auto refs = mode == pb::JOINT_STEPS ? buffer_.SampleJointSteps(count, rng)
                                            : buffer_.SampleAgentRows(count, rng);
  if (refs.empty()) return std::nullopt;
  pb::SampledBatch out;
  out.set_batch_mode(mode);
  for (const auto& ref : refs) {
    Fill(ref.slot, out.add_states(), out.add_next_states());
    if (mode == pb::AGENT_ROWS) out.add_agents(ref.agent);
  }
  return out;
}

int64_t ReplayService::Transitions() const {
  std::lock_guard<std::mutex> lock(mu_);
  return buffer_.transitions();
}

pb::ReplayStatus ReplayService::Status() const {
  const RateLimiter::Stats ls = limiter_.stats();
  std::lock_guard<std::mutex> lock(mu_);
  pb::ReplayStatus s;
  s.set_transitions(buffer_.transitions());
  s.set_capacity_transitions(buffer_.capacity_records() * buffer_.num_aircraft());
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::max(1e-9, std::chrono::duration<double>(now - last_status_).count());
  s.set_inserts_per_s(static_cast<double>(ls.inserted - last_inserted_) / dt);
  s.set_samples_per_s(static_cast<double>(ls.sampled - last_sampled_) / dt);
  last_inserted_ = ls.inserted;
  last_sampled_ = ls.sampled;
  last_status_ = now;
  s.set_insert_wait_s(ls.insert_wait_s);
  s.set_sample_wait_s(ls.sample_wait_s);
  s.set_insert_wait_count(ls.insert_waits);
  s.set_sample_wait_count(ls.sample_waits);
  s.set_dropped_records(dropped_);
  s.set_resident_bytes(buffer_.allocated_bytes());
  s.set_min_size_transitions(min_size_transitions_);
  s.set_samples_per_insert_target(samples_per_insert_);
  s.set_inserted_transitions(ls.inserted);
  return s;
}

void ReplayService::Save(const std::string& path) const {
  Sections extra;
  const RateLimiter::Stats st = limiter_.stats();
  const int64_t counts[2] = {st.inserted, st.sampled};
  extra["limiter"].assign(reinterpret_cast<const char*>(counts), sizeof counts);
  std::lock_guard<std::mutex> lock(mu_);
  const sim::Rng::State rs = rng_.GetState();
  extra["rng"].assign(reinterpret_cast<const char*>(&rs), sizeof rs);
  std::string& streams = extra["rng_streams"];
  for (const auto& [id, rng] : streams_) {
    const sim::Rng::State st = rng.GetState();
    streams.append(reinterpret_cast<const char*>(&id), sizeof id);
    streams.append(reinterpret_cast<const char*>(&st), sizeof st);
  }
  WriteTableFile(path, buffer_, std::move(extra));
}

int64_t ReplayService::Restore(const std::string& path) {
  std::unique_lock<std::mutex> lock(mu_);
  SceneBuffer restored(buffer_.capacity_records() * buffer_.num_aircraft(), buffer_.num_aircraft(),
                       buffer_.min_aircraft());
  const Sections extra = ReadTableFile(path, &restored);
  const auto fixed = [&](const char* name, size_t size) -> const std::string& {
    const auto it = extra.find(name);
    if (it == extra.end() || it->second.size() != size) {
      throw Error(ErrorCode::kCorrupt,
                  "'" + path + "': section '" + name + "' is missing or damaged");
    }
    return it->second;
  };
  int64_t counts[2];
  std::memcpy(counts, fixed("limiter", sizeof counts).data(), sizeof counts);
  if (counts[0] < 0 || counts[1] < 0) {
    throw Error(ErrorCode::kCorrupt, "'" + path + "': negative rate-limiter counts");
  }
  sim::Rng::State rs;
  std::memcpy(&rs, fixed("rng", sizeof rs).data(), sizeof rs);
  std::map<uint32_t, sim::Rng> streams;
  if (const auto it = extra.find("rng_streams"); it != extra.end()) {  // absent before streams
    constexpr size_t kEntry = sizeof(uint32_t) + sizeof(sim::Rng::State);
    if (it->second.size() % kEntry != 0) {
      throw Error(ErrorCode::kCorrupt, "'" + path + "': section 'rng_streams' is damaged");
    }
    for (size_t at = 0; at < it->second.size(); at += kEntry) {
      uint32_t id;
      sim::Rng::State st;
      std::memcpy(&id, it->second.data() + at, sizeof id);
      std::memcpy(&st, it->second.data() + at + sizeof id, sizeof st);
      sim::Rng rng(0);
      rng.SetState(st);
      streams.emplace(id, rng);
    }
  }
  buffer_ = std::move(restored);
  rng_.SetState(rs);
  streams_ = std::move(streams);
  restored_inserted_ = counts[0];
  last_inserted_ = counts[0];
  last_sampled_ = counts[1];
  const int64_t transitions = buffer_.transitions();
  lock.unlock();
  limiter_.Restore(counts[0], counts[1]);
  return transitions;
}

}  // namespace skysep::replay
