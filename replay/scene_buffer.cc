#include "replay/scene_buffer.h"

#include <algorithm>

#include "common/error.h"

namespace skysep::replay {

void PackScene(const sim::Scene& s, std::span<float> out) {
  SKYSEP_CHECK(out.size() == static_cast<size_t>(s.num_aircraft() * kStateFloats),
               "PackScene: wrong buffer size");
  for (int i = 0; i < s.num_aircraft(); ++i) {
    float* a = out.data() + i * kStateFloats;
    a[0] = static_cast<float>(s.x[i]);
    a[1] = static_cast<float>(s.y[i]);
    a[2] = static_cast<float>(s.track[i]);
    a[3] = static_cast<float>(s.speed[i]);
    a[4] = static_cast<float>(s.target_x[i]);
    a[5] = static_cast<float>(s.target_y[i]);
  }
}

void UnpackScene(std::span<const float> packed, sim::Scene* s) {
  const int n = static_cast<int>(packed.size() / kStateFloats);
  s->Resize(n);
  for (int i = 0; i < n; ++i) {
    const float* a = packed.data() + i * kStateFloats;
    s->x[i] = a[0];
    s->y[i] = a[1];
    s->track[i] = a[2];
    s->speed[i] = a[3];
    s->target_x[i] = a[4];
    s->target_y[i] = a[5];
  }
}

SceneBuffer::SceneBuffer(int64_t capacity_transitions, int num_aircraft)
    : n_(num_aircraft),
      capacity_(std::max<int64_t>(2, capacity_transitions / std::max(1, num_aircraft))),
      floats_per_record_(static_cast<int64_t>(num_aircraft) * (kStateFloats + 3)) {
  SKYSEP_CHECK(num_aircraft >= 1, "SceneBuffer needs at least one aircraft");
}

float* SceneBuffer::Floats(int64_t slot) const {
  return chunks_[static_cast<size_t>(slot / kChunk)].get() + (slot % kChunk) * floats_per_record_;
}

bool SceneBuffer::Insert(const StepRecordView& r) {
  const size_t n = static_cast<size_t>(n_);
  if (r.num_aircraft != n_ || r.state.size() != n * kStateFloats ||
      (!r.action.empty() && (r.action.size() != 2 * n || r.reward.size() != n))) {
    return false;
  }
  const int64_t id = inserted_++;
  const int64_t slot = id % capacity_;
  if (slot / kChunk >= static_cast<int64_t>(chunks_.size())) {
    const int64_t records = std::min(kChunk, capacity_ - static_cast<int64_t>(chunks_.size()) * kChunk);
    chunks_.emplace_back(new float[static_cast<size_t>(records * floats_per_record_)]);
    meta_.resize(static_cast<size_t>(std::min(capacity_, static_cast<int64_t>(chunks_.size()) * kChunk)));
  }
  Meta& m = meta_[static_cast<size_t>(slot)];
  if (m.id >= 0 && m.next_id >= 0) --linked_;
  m = Meta();
  m.id = id;
  m.stream = r.stream;
  m.episode = r.episode;
  m.step = r.step_index;
  m.policy_version = r.policy_version;
  m.has_action = !r.action.empty();
  float* f = Floats(slot);
  std::copy(r.state.begin(), r.state.end(), f);
  if (m.has_action) {
    std::copy(r.action.begin(), r.action.end(), f + n * kStateFloats);
    std::copy(r.reward.begin(), r.reward.end(), f + n * (kStateFloats + 2));
  }
  auto tail = std::find_if(tails_.begin(), tails_.end(),
                           [&](const StreamTail& t) { return t.stream == r.stream; });
  if (tail != tails_.end()) {
    const bool follows = tail->episode == r.episode && tail->step + 1 == r.step_index;
    if (follows && tail->id > id - capacity_) {
      Meta& prev = meta_[static_cast<size_t>(tail->id % capacity_)];
      if (prev.id == tail->id && prev.has_action) {
        prev.next_id = id;
        ++linked_;
      }
    }
    *tail = {r.stream, r.episode, r.step_index, id};
  } else {
    tails_.push_back({r.stream, r.episode, r.step_index, id});
  }
  return true;
}

bool SceneBuffer::IsTransition(int64_t slot) const {
  const Meta& m = meta_[static_cast<size_t>(slot)];
  return m.id >= 0 && m.has_action && m.next_id >= 0 && m.next_id > inserted_ - 1 - capacity_ &&
         m.next_id < inserted_;
}

int64_t SceneBuffer::transitions() const { return linked_ * n_; }

int64_t SceneBuffer::Pick(sim::Rng* rng) const {
  const int64_t held = records();
  // Almost every record is a transition (all but an episode's last state), so rejection is
  // cheap; a bounded number of tries guards against a buffer of final states only.
  for (int tries = 0; tries < 1000; ++tries) {
    const int64_t slot = static_cast<int64_t>(rng->Uniform() * static_cast<double>(held));
    if (IsTransition(slot)) return slot;
  }
  return -1;
}

std::vector<SampleRef> SceneBuffer::SampleJointSteps(int count, sim::Rng* rng) const {
  std::vector<SampleRef> out;
  if (linked_ == 0) return out;
  out.reserve(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    const int64_t slot = Pick(rng);
    if (slot < 0) return {};
    out.push_back({slot, -1});
  }
  return out;
}

std::vector<SampleRef> SceneBuffer::SampleAgentRows(int count, sim::Rng* rng) const {
  std::vector<SampleRef> out = SampleJointSteps(count, rng);
  for (auto& s : out) {
    s.agent = std::min(n_ - 1, static_cast<int32_t>(rng->Uniform() * n_));
  }
  return out;
}

void SceneBuffer::ReadScene(int64_t slot, sim::Scene* s) const {
  UnpackScene({Floats(slot), static_cast<size_t>(n_ * kStateFloats)}, s);
}

void SceneBuffer::ReadNextScene(int64_t slot, sim::Scene* s) const {
  const Meta& m = meta_[static_cast<size_t>(slot)];
  SKYSEP_CHECK(IsTransition(slot), "ReadNextScene of a record without a held next state");
  ReadScene(m.next_id % capacity_, s);
}

std::span<const float> SceneBuffer::Action(int64_t slot) const {
  return {Floats(slot) + n_ * kStateFloats, static_cast<size_t>(2 * n_)};
}

std::span<const float> SceneBuffer::Reward(int64_t slot) const {
  return {Floats(slot) + n_ * (kStateFloats + 2), static_cast<size_t>(n_)};
}

uint64_t SceneBuffer::PolicyVersion(int64_t slot) const {
  return meta_[static_cast<size_t>(slot)].policy_version;
}

int64_t SceneBuffer::allocated_bytes() const {
  int64_t floats = 0;
  for (size_t c = 0; c < chunks_.size(); ++c) {
    floats += std::min(kChunk, capacity_ - static_cast<int64_t>(c) * kChunk) * floats_per_record_;
  }
  return floats * static_cast<int64_t>(sizeof(float)) +
         static_cast<int64_t>(meta_.capacity() * sizeof(Meta));
}

}  // namespace skysep::replay
