#include "common/step_codec.h"

#include <algorithm>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep::wire {

void PackScene(const sim::Scene& s, std::span<float> out) {
  SKYSEP_CHECK(out.size() == static_cast<size_t>(s.num_aircraft() * kStateFloats),
               "PackScene: wrong buffer size");
  for (int i = 0; i < s.num_aircraft(); ++i) {
    float* a = out.data() + i * kStateFloats;
    a[kColX] = static_cast<float>(s.x[i]);
    a[kColY] = static_cast<float>(s.y[i]);
    a[kColTrack] = static_cast<float>(s.track[i]);
    a[kColSpeed] = static_cast<float>(s.speed[i]);
    a[kColTargetX] = static_cast<float>(s.target_x[i]);
    a[kColTargetY] = static_cast<float>(s.target_y[i]);
  }
}

void UnpackScene(std::span<const float> packed, sim::Scene* s) {
  const int n = static_cast<int>(packed.size() / kStateFloats);
  s->Resize(n);
  for (int i = 0; i < n; ++i) {
    const float* a = packed.data() + i * kStateFloats;
    s->x[i] = a[kColX];
    s->y[i] = a[kColY];
    s->track[i] = a[kColTrack];
    s->speed[i] = a[kColSpeed];
    s->target_x[i] = a[kColTargetX];
    s->target_y[i] = a[kColTargetY];
  }
}

pb::StepRecord* AppendRecord(pb::StepBatch* batch, uint32_t actor_id, uint32_t env_id,
                             uint64_t episode, int32_t step_index, uint64_t policy_version,
                             const sim::Scene& scene, std::span<const double> actions,
                             std::span<const float> rewards) {
  pb::StepRecord* r = batch->add_records();
  r->set_actor_id(actor_id);
  r->set_env_id(env_id);
  r->set_episode(episode);
  r->set_step_index(step_index);
  r->set_policy_version(policy_version);
  r->set_num_aircraft(scene.num_aircraft());
  auto* state = r->mutable_state();
  state->Resize(scene.num_aircraft() * kStateFloats, 0.f);
  PackScene(scene, {state->mutable_data(), static_cast<size_t>(state->size())});
  for (double v : actions) r->add_action(static_cast<float>(std::clamp(v, -1.0, 1.0)));
  r->mutable_reward()->Add(rewards.begin(), rewards.end());
  return r;
}

StepRecordView ViewOf(const pb::StepRecord& r) {
  StepRecordView v;
  v.stream = StreamOf(r.actor_id(), r.env_id());
  v.episode = r.episode();
  v.step_index = r.step_index();
  v.num_aircraft = r.num_aircraft();
  v.state = {r.state().data(), static_cast<size_t>(r.state_size())};
  v.action = {r.action().data(), static_cast<size_t>(r.action_size())};
  v.reward = {r.reward().data(), static_cast<size_t>(r.reward_size())};
  v.policy_version = r.policy_version();
  return v;
}

std::string CheckShape(int64_t n, size_t state, size_t action, size_t reward) {
  if (n < 1) return fmt::format("num_aircraft = {}: must be >= 1", n);
  const size_t un = static_cast<size_t>(n);
  if (state != un * kStateFloats) {
    return fmt::format("state has {} values: must have {} ({} aircraft x {})", state,
                       un * kStateFloats, n, static_cast<int>(kStateFloats));
  }
  if (action == 0 && reward != 0) return "reward without action";
  if (action != 0 && (action != 2 * un || reward != un)) {
    return fmt::format("action has {} and reward {} values: must have {} and {}", action, reward,
                       2 * un, un);
  }
  return "";
}

}  // namespace skysep::wire
