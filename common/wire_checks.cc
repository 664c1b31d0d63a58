#include "common/wire_checks.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include <fmt/format.h>

#include "common/sim/params.h"

namespace skysep::wire {

std::string CheckStepRecord(const pb::StepRecord& r, const RecordLimits& l) {
  if (l.min_aircraft > 0 && l.min_aircraft < l.num_aircraft) {
    if (r.num_aircraft() < l.min_aircraft || r.num_aircraft() > l.num_aircraft) {
      return fmt::format("num_aircraft = {}: this run has {} to {}", r.num_aircraft(),
                         l.min_aircraft, l.num_aircraft);
    }
  } else if (r.num_aircraft() != l.num_aircraft) {
    return fmt::format("num_aircraft = {}: this run has {}", r.num_aircraft(), l.num_aircraft);
  }
  if (r.step_index() < 0 || r.step_index() > l.episode_steps) {
    return fmt::format("step_index = {}: must be in [0, {}]", r.step_index(), l.episode_steps);
  }
  if (std::string why =
          CheckShape(r.num_aircraft(), static_cast<size_t>(r.state_size()),
                     static_cast<size_t>(r.action_size()), static_cast<size_t>(r.reward_size()));
      !why.empty()) {
    return why;
  }
  for (int k = 0; k < r.state_size(); ++k) {
    const float v = r.state(k);
    const int c = k % kStateFloats;
    if (!std::isfinite(v)) return fmt::format("state[{}] = {}: must be finite", k, v);
    if ((c == kColX || c == kColY || c == kColTargetX || c == kColTargetY) &&
        std::abs(v) > l.max_abs_position_m) {
      return fmt::format("state[{}] = {}: |position| must be <= {} m", k, v, l.max_abs_position_m);
    }
    if (c == kColTrack && (v < 0 || v > 2 * M_PI + 1e-3)) {
      return fmt::format("state[{}] = {}: track must be in [0, 2 pi]", k, v);
    }
    if (c == kColSpeed && (v < 0 || v > l.max_speed_mps)) {
      return fmt::format("state[{}] = {}: speed must be in [0, {}] m/s", k, v, l.max_speed_mps);
    }
  }
  for (int k = 0; k < r.action_size(); ++k) {
    const float v = r.action(k);
    if (!(v >= -1.f && v <= 1.f)) return fmt::format("action[{}] = {}: must be in [-1, 1]", k, v);
  }
  for (int k = 0; k < r.reward_size(); ++k) {
    const float v = r.reward(k);
    if (!std::isfinite(v) || std::abs(v) > l.max_abs_reward) {
      return fmt::format("reward[{}] = {}: must be finite, |r| <= {:.6g}", k, v, l.max_abs_reward);
    }
    if (v > l.max_reward) {
      return fmt::format(
          "reward[{}] = {}: no step of this run scores above {:.6g} (rewards are "
          "penalties)",
          k, v, l.max_reward);
    }
  }
  return "";
}

namespace {

std::string NotFrom(std::string_view sender, std::string_view role) {
  return fmt::format("sender '{}': only the run's {} sends this", sender, role);
}

std::string RequireFinite(std::initializer_list<std::pair<const char*, double>> fields) {
  for (const auto& [name, v] : fields) {
    if (!std::isfinite(v)) return fmt::format("{} = {}: must be finite", name, v);
  }
  return "";
}

// Each value in [0, its limit]; a status cannot report a negative or absurd rate.
std::string RequireInRange(std::initializer_list<std::tuple<const char*, double, double>> fields) {
  for (const auto& [name, v, limit] : fields) {
    if (!(v >= 0 && v <= limit))
      return fmt::format("{} = {}: must be in [0, {:g}]", name, v, limit);
  }
  return "";
}

std::string RequireNonNegative(std::initializer_list<std::pair<const char*, int64_t>> fields) {
  for (const auto& [name, v] : fields) {
    if (v < 0) return fmt::format("{} = {}: must be >= 0", name, v);
  }
  return "";
}

}  // namespace

RunLimits RunLimitsFor(const pb::Config& c) {
  const sim::EnvParams p = sim::ResolveEnvParams(c.env());
  RunLimits l;
  l.record.num_aircraft = p.num_aircraft;
  l.record.min_aircraft = p.mixed_traffic() ? p.num_aircraft_min : 0;
  l.record.episode_steps = p.episode_steps;
  // r_i = drift_weight |drift| + intrusion_weight * (intruders, or 1), |drift| <= pi.
  l.record.max_abs_reward = 1e-3 + 1.001 * (std::abs(p.drift_weight) * M_PI +
                                            std::abs(p.intrusion_weight) * (p.num_aircraft - 1));
  // Both weights are <= 0 (env's validation): every r_i is <= 0.
  l.record.max_reward = 1e-6;
  l.max_batch_size = c.learner().batch_size();
  l.num_learners = c.learner().num_learners();
  l.num_envs = c.actor().num_envs();
  l.dt_s = p.dt_s;
  return l;
}

int64_t ActorIdOf(std::string_view sender) {
  constexpr std::string_view kPrefix = "actor-";
  if (sender.size() <= kPrefix.size() || sender.size() > kPrefix.size() + 6 ||
      sender.substr(0, kPrefix.size()) != kPrefix) {
    return -1;
  }
  int64_t id = 0;
  for (char ch : sender.substr(kPrefix.size())) {
    if (ch < '0' || ch > '9') return -1;
    id = id * 10 + (ch - '0');
  }
  return id <= kMaxActorId ? id : -1;
}

std::string CheckStepBatch(const pb::StepBatch& m, std::string_view sender, const RunLimits&) {
  const int64_t id = ActorIdOf(sender);
  if (id < 0) return NotFrom(sender, "actors (actor-<id>)");
  if (m.records_size() < 1 || m.records_size() > kMaxRecordsPerBatch) {
    return fmt::format("records has {} entries: must be in [1, {}]", m.records_size(),
                       kMaxRecordsPerBatch);
  }
  for (int k = 0; k < m.records_size(); ++k) {
    if (m.records(k).actor_id() != id) {
      return fmt::format("records[{}].actor_id = {}: the sender is {}", k, m.records(k).actor_id(),
                         sender);
    }
  }
  return "";
}

std::string CheckBatchRequest(const pb::BatchRequest& m, std::string_view sender,
                              const RunLimits& l) {
  if (sender != "learner") return NotFrom(sender, "learner");
  if (m.batch_mode() != pb::JOINT_STEPS && m.batch_mode() != pb::AGENT_ROWS) {
    return fmt::format("batch_mode = {}: must be 0 (joint steps) or 1 (agent rows)",
                       m.batch_mode());
  }
  if (m.batch_size() < 1 || m.batch_size() > l.max_batch_size) {
    return fmt::format("batch_size = {}: must be in [1, {}] (learner.batch_size)", m.batch_size(),
                       l.max_batch_size);
  }
  if (m.stream() >= static_cast<uint32_t>(l.num_learners)) {
    return fmt::format("stream = {}: must be < {} (learner.num_learners)", m.stream(),
                       l.num_learners);
  }
  return "";
}

std::string CheckSampledBatch(const pb::SampledBatch& m, std::string_view sender,
                              const RunLimits& l) {
  if (sender != "replay") return NotFrom(sender, "replay service");
  const bool rows = m.batch_mode() == pb::AGENT_ROWS;
  if (!rows && m.batch_mode() != pb::JOINT_STEPS) {
    return fmt::format("batch_mode = {}: must be 0 (joint steps) or 1 (agent rows)",
                       m.batch_mode());
  }
  const int count = m.states_size();
  if (count < 1 || count > l.max_batch_size) {
    return fmt::format("states has {} transitions: must be in [1, {}]", count, l.max_batch_size);
  }
  if (m.next_states_size() != count || m.agents_size() != (rows ? count : 0)) {
    return fmt::format("{} states, {} next states and {} agents: must be {}, {} and {}", count,
                       m.next_states_size(), m.agents_size(), count, count, rows ? count : 0);
  }
  for (int k = 0; k < count; ++k) {
    const pb::StepRecord& s = m.states(k);
    if (std::string why = CheckStepRecord(s, l.record); !why.empty()) {
      return fmt::format("states[{}]: {}", k, why);
    }
    if (s.action_size() == 0) return fmt::format("states[{}]: a final state has no action", k);
    const pb::StepRecord& n = m.next_states(k);
    if (std::string why = CheckStepRecord(n, l.record); !why.empty()) {
      return fmt::format("next_states[{}]: {}", k, why);
    }
    if (n.num_aircraft() != s.num_aircraft()) {
      return fmt::format("next_states[{}].num_aircraft = {}: the state has {}", k, n.num_aircraft(),
                         s.num_aircraft());
    }
    if (rows && (m.agents(k) < 0 || m.agents(k) >= s.num_aircraft())) {
      return fmt::format("agents[{}] = {}: must be in [0, {})", k, m.agents(k), s.num_aircraft());
    }
  }
  return "";
}

std::string CheckEpisodeReport(const pb::EpisodeReport& m, std::string_view sender,
                               const RunLimits& l) {
  const int64_t id = ActorIdOf(sender);
  if (id < 0) return NotFrom(sender, "actors (actor-<id>)");
  if (m.actor_id() != id)
    return fmt::format("actor_id = {}: the sender is {}", m.actor_id(), sender);
  if (m.env_id() >= static_cast<uint32_t>(l.num_envs)) {
    return fmt::format("env_id = {}: must be < {} (actor.num_envs)", m.env_id(), l.num_envs);
  }
  if (std::string why = RequireFinite(
          {{"reward", m.reward()}, {"intrusions", m.intrusions()}, {"drift_deg", m.drift_deg()}});
      !why.empty()) {
    return why;
  }
  const double max_reward = l.record.episode_steps * l.record.max_abs_reward;
  if (std::abs(m.reward()) > max_reward) {
    return fmt::format("reward = {}: an episode of this run scores within +-{:.6g}", m.reward(),
                       max_reward);
  }
  if (m.reward() > l.record.episode_steps * l.record.max_reward) {
    return fmt::format(
        "reward = {}: no episode of this run scores above {:.6g} (rewards are "
        "penalties)",
        m.reward(), l.record.episode_steps * l.record.max_reward);
  }
  if (m.intrusions() < 0 || m.intrusions() > l.record.episode_steps) {
    return fmt::format("intrusions = {}: must be in [0, {}] (env.episode_steps)", m.intrusions(),
                       l.record.episode_steps);
  }
  if (m.drift_deg() < 0 || m.drift_deg() > 180) {
    return fmt::format("drift_deg = {}: must be in [0, 180]", m.drift_deg());
  }
  if (m.policy_version() > kMaxWeightsVersion) {
    return fmt::format("policy_version = {}: must be <= 2^40", m.policy_version());
  }
  // A pair enters loss of separation at most once per step.
  const double n = l.record.num_aircraft;
  const double max_los = n * (n - 1) / 2 * l.record.episode_steps;
  if (m.los_events() < 0 || static_cast<double>(m.los_events()) > max_los) {
    return fmt::format("los_events = {}: must be in [0, {:.0f}] (pairs x env.episode_steps)",
                       m.los_events(), max_los);
  }
  if (std::string why = RequireFinite({{"aircraft_hours", m.aircraft_hours()},
                                       {"min_separation_frac", m.min_separation_frac()}});
      !why.empty()) {
    return why;
  }
  const double max_hours = n * l.record.episode_steps * l.dt_s / 3600.0;
  // The actor sums dt/3600 per aircraft and step: allow its rounding.
  if (m.aircraft_hours() < 0 || m.aircraft_hours() > max_hours * (1 + 1e-9)) {
    return fmt::format("aircraft_hours = {}: must be in [0, {:.6g}]", m.aircraft_hours(),
                       max_hours);
  }
  if (m.min_separation_frac() < 0 || m.min_separation_frac() > kMaxSeparationFrac) {
    return fmt::format("min_separation_frac = {}: must be in [0, {:.6g}]", m.min_separation_frac(),
                       kMaxSeparationFrac);
  }
  const double max_overrides = n * l.record.episode_steps;
  if (m.shield_overrides() < 0 || static_cast<double>(m.shield_overrides()) > max_overrides) {
    return fmt::format(
        "shield_overrides = {}: must be in [0, {:.0f}] (aircraft x env.episode_steps)",
        m.shield_overrides(), max_overrides);
  }
  return "";
}

std::string CheckWeights(const pb::Weights& m, std::string_view sender) {
  if (sender != "learner") return NotFrom(sender, "learner");
  if (m.version() > kMaxWeightsVersion) {
    return fmt::format("version = {}: must be <= 2^40 (more updates than any run makes)",
                       m.version());
  }
  if (m.blob().empty()) return "blob is empty";
  return "";
}

std::string CheckRunControl(const pb::RunControl&, std::string_view sender) {
  return sender == "learner" ? "" : NotFrom(sender, "learner");
}

std::string CheckInsertPermit(const pb::InsertPermit& m, std::string_view sender) {
  if (sender != "replay") return NotFrom(sender, "replay service");
  for (const auto& s : m.last_step_messages()) {
    if (ActorIdOf(s.sender()) < 0) {
      return fmt::format("last_step_messages names '{}': not an actor (actor-<id>)", s.sender());
    }
  }
  return RequireNonNegative({{"inserted_transitions", m.inserted_transitions()}});
}

std::string CheckReplayStatus(const pb::ReplayStatus& m, std::string_view sender) {
  if (sender != "replay") return NotFrom(sender, "replay service");
  if (std::string why =
          RequireFinite({{"inserts_per_s", m.inserts_per_s()},
                         {"samples_per_s", m.samples_per_s()},
                         {"insert_wait_s", m.insert_wait_s()},
                         {"sample_wait_s", m.sample_wait_s()},
                         {"samples_per_insert_target", m.samples_per_insert_target()}});
      !why.empty()) {
    return why;
  }
  if (std::string why =
          RequireInRange({{"inserts_per_s", m.inserts_per_s(), kMaxRate},
                          {"samples_per_s", m.samples_per_s(), kMaxRate},
                          {"insert_wait_s", m.insert_wait_s(), 1e12},
                          {"sample_wait_s", m.sample_wait_s(), 1e12},
                          {"samples_per_insert_target", m.samples_per_insert_target(), 1e6}});
      !why.empty()) {
    return why;
  }
  return RequireNonNegative({{"transitions", m.transitions()},
                             {"capacity_transitions", m.capacity_transitions()},
                             {"dropped_records", m.dropped_records()},
                             {"resident_bytes", m.resident_bytes()},
                             {"min_size_transitions", m.min_size_transitions()},
                             {"inserted_transitions", m.inserted_transitions()}});
}

std::string CheckLearnerStatus(const pb::LearnerStatus& m, std::string_view sender) {
  if (sender != "learner") return NotFrom(sender, "learner");
  // Losses may legitimately be anything finite; a diverged learner stops instead of reporting.
  if (std::string why =
          RequireFinite({{"updates_per_s", m.updates_per_s()},
                         {"critic_loss", m.critic_loss()},
                         {"actor_loss", m.actor_loss()},
                         {"alpha", m.alpha()},
                         {"entropy", m.entropy()},
                         {"policy_lag", m.policy_lag()},
                         {"wait_fraction", m.wait_fraction()},
                         {"collective_fraction", m.collective_fraction()},
                         {"collective_bytes_per_update", m.collective_bytes_per_update()}});
      !why.empty()) {
    return why;
  }
  if (std::string why =
          RequireInRange({{"updates_per_s", m.updates_per_s(), kMaxRate},
                          {"policy_lag", m.policy_lag(), 1e12},
                          {"wait_fraction", m.wait_fraction(), 1},
                          {"collective_fraction", m.collective_fraction(), 1},
                          {"collective_bytes_per_update", m.collective_bytes_per_update(), 1e15}});
      !why.empty()) {
    return why;
  }
  if (!m.precision().empty() && m.precision() != "fp32" && m.precision() != "bf16") {
    return fmt::format("precision ({} bytes): must be 'fp32' or 'bf16'", m.precision().size());
  }
  if (m.num_learners() < 0 || m.num_learners() > 64 || m.rank() < 0 ||
      m.rank() >= std::max(1, m.num_learners())) {
    return fmt::format("rank = {}, num_learners = {}: need 0 <= rank < num_learners <= 64",
                       m.rank(), m.num_learners());
  }
  return RequireNonNegative({{"updates", m.updates()},
                             {"episodes", m.episodes()},
                             {"episodes_target", m.episodes_target()}});
}

std::string CheckActorStatus(const pb::ActorStatus& m, std::string_view sender,
                             const RunLimits& l) {
  const int64_t id = ActorIdOf(sender);
  if (id < 0) return NotFrom(sender, "actors (actor-<id>)");
  if (m.actor_id() != id)
    return fmt::format("actor_id = {}: the sender is {}", m.actor_id(), sender);
  if (m.num_envs() < 1 || m.num_envs() > l.num_envs) {
    return fmt::format("num_envs = {}: must be in [1, {}] (actor.num_envs)", m.num_envs(),
                       l.num_envs);
  }
  if (std::string why = RequireInRange({{"env_steps_per_s", m.env_steps_per_s(), kMaxRate},
                                        {"transitions_per_s", m.transitions_per_s(), kMaxRate},
                                        {"held_fraction", m.held_fraction(), 1}});
      !why.empty()) {
    return why;
  }
  if (m.policy_version() > kMaxWeightsVersion) {
    return fmt::format("policy_version = {}: must be <= 2^40", m.policy_version());
  }
  return RequireNonNegative({{"env_steps", m.env_steps()}, {"episodes", m.episodes()}});
}

std::string CheckEpisodeTrajectory(const pb::EpisodeTrajectory& m, std::string_view sender,
                                   const RunLimits& l) {
  const int64_t id = ActorIdOf(sender);
  if (id < 0) return NotFrom(sender, "actors (actor-<id>)");
  if (m.actor_id() != id)
    return fmt::format("actor_id = {}: the sender is {}", m.actor_id(), sender);
  const int64_t n = m.num_aircraft();
  if (n < 1 || n > l.record.num_aircraft) {
    return fmt::format("num_aircraft = {}: must be in [1, {}]", n, l.record.num_aircraft);
  }
  const int64_t frames = m.frames();
  if (frames < 1 || frames > static_cast<int64_t>(l.record.episode_steps) + 1) {
    return fmt::format("frames = {}: must be in [1, {}] (env.episode_steps + 1)", frames,
                       static_cast<int64_t>(l.record.episode_steps) + 1);
  }
  if (m.airspace_xy_size() % 2 != 0 || m.airspace_xy_size() < 6 ||
      m.airspace_xy_size() > 2 * kMaxAirspaceVertices) {
    return fmt::format("airspace_xy has {} values: must be 3 to {} (x, y) pairs",
                       m.airspace_xy_size(), kMaxAirspaceVertices);
  }
  if (m.target_xy_size() != 2 * n) {
    return fmt::format("target_xy has {} values: must be 2 x num_aircraft = {}", m.target_xy_size(),
                       2 * n);
  }
  if (m.xy_size() != 2 * n * frames) {
    return fmt::format("xy has {} values: must be 2 x num_aircraft x frames = {}", m.xy_size(),
                       2 * n * frames);
  }
  if (static_cast<int64_t>(m.conflict().size()) != n * frames) {
    return fmt::format("conflict has {} bytes: must be num_aircraft x frames = {}",
                       m.conflict().size(), n * frames);
  }
  for (char c : m.conflict()) {
    if (c != 0 && c != 1)
      return fmt::format("conflict holds {}: must be 0 or 1", static_cast<int>(c));
  }
  const double lim = l.record.max_abs_position_m;
  for (const auto* xs : {&m.airspace_xy(), &m.target_xy(), &m.xy()}) {
    for (float v : *xs) {
      if (!(std::abs(v) <= lim))
        return fmt::format("a position is {}: must be within +-{:g} m", v, lim);
    }
  }
  if (std::string why = RequireFinite({{"dt_s", m.dt_s()},
                                       {"separation_m", m.separation_m()},
                                       {"reward", m.reward()},
                                       {"intrusions", m.intrusions()},
                                       {"drift_deg", m.drift_deg()}});
      !why.empty()) {
    return why;
  }
  if (!(m.dt_s() > 0 && m.dt_s() <= l.dt_s * (l.record.episode_steps + 1))) {
    return fmt::format("dt_s = {}: must be in (0, {:g}]", m.dt_s(),
                       l.dt_s * (l.record.episode_steps + 1));
  }
  if (!(m.separation_m() > 0 && m.separation_m() <= lim)) {
    return fmt::format("separation_m = {}: must be in (0, {:g}]", m.separation_m(), lim);
  }
  if (m.policy_version() > kMaxWeightsVersion) {
    return fmt::format("policy_version = {}: must be <= 2^40", m.policy_version());
  }
  return "";
}

std::string CheckStoreRequest(const pb::StoreRequest& m, std::string_view sender,
                              const RunLimits& l) {
  if (sender != "learner") return NotFrom(sender, "learner");
  if (m.rank() < 1 || m.rank() >= static_cast<uint32_t>(l.num_learners)) {
    return fmt::format("rank = {}: must be in [1, {}) (learner.num_learners; rank 0 answers)",
                       m.rank(), l.num_learners);
  }
  if (!pb::StoreRequest::Op_IsValid(m.op()))
    return fmt::format("op = {}: unknown", static_cast<int>(m.op()));
  const int want_min = m.op() == pb::StoreRequest::NUM_KEYS ? 0 : 1;
  const int want_max = m.op() == pb::StoreRequest::CHECK      ? kMaxStoreKeys
                       : m.op() == pb::StoreRequest::NUM_KEYS ? 0
                                                              : 1;
  if (m.keys_size() < want_min || m.keys_size() > want_max) {
    return fmt::format("keys: {} for op {}: must be {}{}", m.keys_size(),
                       pb::StoreRequest::Op_Name(m.op()), want_min,
                       want_max == want_min ? "" : fmt::format(" to {}", want_max));
  }
  for (const auto& k : m.keys()) {
    if (k.empty() || k.size() > kMaxStoreKeyBytes) {
      return fmt::format("a key of {} bytes: must be 1 to {}", k.size(), kMaxStoreKeyBytes);
    }
  }
  if (m.value().size() > kMaxStoreValueBytes || m.expected().size() > kMaxStoreValueBytes) {
    return fmt::format("value of {} bytes: must be at most {}",
                       std::max(m.value().size(), m.expected().size()), kMaxStoreValueBytes);
  }
  return "";
}

std::string CheckStoreReply(const pb::StoreReply& m, std::string_view sender, const RunLimits& l) {
  if (sender != "learner") return NotFrom(sender, "learner");
  if (m.rank() < 1 || m.rank() >= static_cast<uint32_t>(l.num_learners)) {
    return fmt::format("rank = {}: must be in [1, {}) (learner.num_learners)", m.rank(),
                       l.num_learners);
  }
  if (m.value().size() > kMaxStoreValueBytes) {
    return fmt::format("value of {} bytes: must be at most {}", m.value().size(),
                       kMaxStoreValueBytes);
  }
  return "";
}

}  // namespace skysep::wire
