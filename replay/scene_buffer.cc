#include "replay/scene_buffer.h"

#include <algorithm>
#include <cstring>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep::replay {

SceneBuffer::SceneBuffer(int64_t capacity_transitions, int num_aircraft, int min_aircraft)
    : n_(num_aircraft),
      min_n_(min_aircraft > 0 ? std::min(min_aircraft, num_aircraft) : num_aircraft),
      capacity_(std::max<int64_t>(2, capacity_transitions / std::max(1, num_aircraft))),
      floats_per_record_(static_cast<int64_t>(num_aircraft) * (kStateFloats + 3)) {
  SKYSEP_CHECK(num_aircraft >= 1, "SceneBuffer needs at least one aircraft");
}

float* SceneBuffer::Floats(int64_t slot) const {
  return chunks_[static_cast<size_t>(slot / kChunk)].get() + (slot % kChunk) * floats_per_record_;
}

bool SceneBuffer::Insert(const StepRecordView& r) {
  if (r.num_aircraft < min_n_ || r.num_aircraft > n_) return false;
  const size_t cap = static_cast<size_t>(n_);  // slot layout: state, actions, rewards of n_
  if (!wire::CheckShape(r.num_aircraft, r.state.size(), r.action.size(), r.reward.size()).empty()) {
    return false;
  }
  const int64_t id = inserted_++;
  const int64_t slot = id % capacity_;
  if (slot / kChunk >= static_cast<int64_t>(chunks_.size())) {
    const int64_t records =
        std::min(kChunk, capacity_ - static_cast<int64_t>(chunks_.size()) * kChunk);
    chunks_.emplace_back(new float[static_cast<size_t>(records * floats_per_record_)]());
    meta_.resize(
        static_cast<size_t>(std::min(capacity_, static_cast<int64_t>(chunks_.size()) * kChunk)));
  }
  Meta& m = meta_[static_cast<size_t>(slot)];
  if (m.id >= 0 && m.next_id >= 0) {
    --linked_;
    linked_agents_ -= m.n;
  }
  m = Meta();
  m.id = id;
  m.stream = r.stream;
  m.episode = r.episode;
  m.step = r.step_index;
  m.n = r.num_aircraft;
  m.policy_version = r.policy_version;
  m.has_action = !r.action.empty();
  float* f = Floats(slot);
  std::copy(r.state.begin(), r.state.end(), f);
  if (m.has_action) {
    std::copy(r.action.begin(), r.action.end(), f + cap * kStateFloats);
    std::copy(r.reward.begin(), r.reward.end(), f + cap * (kStateFloats + 2));
  }
  auto tail = std::find_if(tails_.begin(), tails_.end(),
                           [&](const StreamTail& t) { return t.stream == r.stream; });
  if (tail != tails_.end()) {
    const bool follows = tail->episode == r.episode && tail->step + 1 == r.step_index;
    if (follows && tail->id > id - capacity_) {
      Meta& prev = meta_[static_cast<size_t>(tail->id % capacity_)];
      if (prev.id == tail->id && prev.has_action && prev.n == m.n) {
        prev.next_id = id;
        ++linked_;
        linked_agents_ += prev.n;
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

int64_t SceneBuffer::transitions() const { return linked_agents_; }

int SceneBuffer::RecordAircraft(int64_t slot) const { return meta_[static_cast<size_t>(slot)].n; }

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
  if (min_n_ == n_) {  // one aircraft count: a uniform record, then a uniform aircraft
    std::vector<SampleRef> out = SampleJointSteps(count, rng);
    for (auto& s : out) s.agent = std::min(n_ - 1, static_cast<int32_t>(rng->Uniform() * n_));
    return out;
  }
  // Mixed traffic: an aircraft slot uniform in [0, n_) of a uniform record, redrawn when the
  // record has fewer aircraft, is uniform over all aircraft transitions.
  std::vector<SampleRef> out;
  if (linked_ == 0) return out;
  out.reserve(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    int64_t slot = -1;
    int32_t agent = 0;
    for (int tries = 0; tries < 1000 && slot < 0; ++tries) {
      const int64_t s = Pick(rng);
      if (s < 0) return {};
      agent = std::min(n_ - 1, static_cast<int32_t>(rng->Uniform() * n_));
      if (agent < meta_[static_cast<size_t>(s)].n) slot = s;
    }
    if (slot < 0) return {};
    out.push_back({slot, agent});
  }
  return out;
}

std::span<const float> SceneBuffer::State(int64_t slot) const {
  const int n = meta_[static_cast<size_t>(slot)].n;
  return {Floats(slot), static_cast<size_t>(n * kStateFloats)};
}

std::span<const float> SceneBuffer::NextState(int64_t slot) const {
  const Meta& m = meta_[static_cast<size_t>(slot)];
  SKYSEP_CHECK(IsTransition(slot), "NextState of a record without a held next state");
  return State(m.next_id % capacity_);
}

void SceneBuffer::ReadScene(int64_t slot, sim::Scene* s) const {
  wire::UnpackScene(State(slot), s);
}

void SceneBuffer::ReadNextScene(int64_t slot, sim::Scene* s) const {
  wire::UnpackScene(NextState(slot), s);
}

std::span<const float> SceneBuffer::Action(int64_t slot) const {
  const int n = meta_[static_cast<size_t>(slot)].n;
  return {Floats(slot) + n_ * kStateFloats, static_cast<size_t>(2 * n)};
}

std::span<const float> SceneBuffer::Reward(int64_t slot) const {
  const int n = meta_[static_cast<size_t>(slot)].n;
  return {Floats(slot) + n_ * (kStateFloats + 2), static_cast<size_t>(n)};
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

namespace {

template <class T>
void Put(std::string* out, T v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

// Reads fixed-size fields from one section; throws Error(kCorrupt) past its end.
class Reader {
 public:
  Reader(std::string_view data, const char* name) : data_(data), name_(name) {}
  template <class T>
  T Get() {
    T v;
    if (pos_ + sizeof(T) > data_.size()) {
      throw Error(ErrorCode::kCorrupt,
                  fmt::format("replay table: section '{}' is truncated", name_));
    }
    std::memcpy(&v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  bool at_end() const { return pos_ == data_.size(); }

 private:
  std::string_view data_;
  const char* name_;
  size_t pos_ = 0;
};

// Bytes of one record's metadata in a saved table: id, next id, stream, episode, policy
// version, step, has-action.
constexpr size_t kSavedMetaBytes = 5 * sizeof(int64_t) + sizeof(int32_t) + sizeof(uint8_t);

std::string_view Section(const SectionViews& sections, const char* name) {
  const auto it = sections.find(name);
  if (it == sections.end()) {
    throw Error(ErrorCode::kCorrupt, fmt::format("replay table: section '{}' is missing", name));
  }
  return it->second;
}

}  // namespace

void SceneBuffer::Save(Sections* out) const {
  SectionPieces records;
  Save(out, &records);
  std::string& all = (*out)[records.name];
  for (const std::string_view p : records.pieces) all += p;
}

void SceneBuffer::Restore(const Sections& sections) {
  SectionViews views;
  for (const auto& [name, data] : sections) views.emplace(name, data);
  Restore(views);
}

void SceneBuffer::Save(Sections* out, SectionPieces* records) const {
  std::string shape;
  Put<int64_t>(&shape, n_);
  Put<int64_t>(&shape, capacity_);
  Put<int64_t>(&shape, inserted_);
  Put<int64_t>(&shape, linked_);
  Put<int64_t>(&shape, static_cast<int64_t>(meta_.size()));
  std::string meta;
  meta.reserve(meta_.size() * kSavedMetaBytes);
  for (const Meta& m : meta_) {
    Put<int64_t>(&meta, m.id);
    Put<int64_t>(&meta, m.next_id);
    Put<uint64_t>(&meta, m.stream);
    Put<uint64_t>(&meta, m.episode);
    Put<uint64_t>(&meta, m.policy_version);
    Put<int32_t>(&meta, m.step);
    Put<uint8_t>(&meta, m.has_action ? 1 : 0);
  }
  records->name = "table.records";
  records->pieces.clear();
  for (size_t c = 0; c < chunks_.size(); ++c) {
    const int64_t n = std::min<int64_t>(
        kChunk, static_cast<int64_t>(meta_.size()) - static_cast<int64_t>(c) * kChunk);
    records->pieces.emplace_back(reinterpret_cast<const char*>(chunks_[c].get()),
                                 static_cast<size_t>(n * floats_per_record_) * sizeof(float));
  }
  // Aircraft per record (a section of its own: tables saved before mixed traffic lack it,
  // and every record of theirs has num_aircraft aircraft).
  std::string counts;
  counts.reserve(meta_.size() * sizeof(int32_t));
  for (const Meta& m : meta_) Put<int32_t>(&counts, m.n);
  std::string tails;
  for (const StreamTail& t : tails_) {
    Put<uint64_t>(&tails, t.stream);
    Put<uint64_t>(&tails, t.episode);
    Put<int32_t>(&tails, t.step);
    Put<int64_t>(&tails, t.id);
  }
  (*out)["table.shape"] = std::move(shape);
  (*out)["table.meta"] = std::move(meta);
  (*out)["table.tails"] = std::move(tails);
  (*out)["table.counts"] = std::move(counts);
}

void SceneBuffer::Restore(const SectionViews& sections) {
  Reader shape(Section(sections, "table.shape"), "table.shape");
  const auto n = shape.Get<int64_t>();
  const auto capacity = shape.Get<int64_t>();
  const auto inserted = shape.Get<int64_t>();
  const auto linked = shape.Get<int64_t>();
  const auto slots = shape.Get<int64_t>();
  if (n != n_ || capacity != capacity_) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("replay table: saved with {} aircraft and {} records of capacity; this "
                            "run has {} aircraft and {} records (env.num_aircraft, "
                            "replay.capacity_transitions)",
                            n, capacity, n_, capacity_));
  }
  // Chunks are allocated as records arrive, so the slot count follows from the insert count.
  const int64_t held = inserted < 0 ? -1 : std::min(inserted, capacity_);
  const int64_t expected_slots = std::min(capacity_, (held + kChunk - 1) / kChunk * kChunk);
  if (inserted < 0 || slots != expected_slots || linked < 0 || linked > held) {
    throw Error(ErrorCode::kCorrupt, "replay table: inconsistent shape");
  }
  const std::string_view meta_bytes = Section(sections, "table.meta");
  const std::string_view floats = Section(sections, "table.records");
  const size_t record_bytes = static_cast<size_t>(floats_per_record_) * sizeof(float);
  if (meta_bytes.size() != static_cast<size_t>(slots) * kSavedMetaBytes ||
      floats.size() != static_cast<size_t>(slots) * record_bytes) {
    throw Error(ErrorCode::kCorrupt, "replay table: record sections do not match its shape");
  }
  std::vector<Meta> meta(static_cast<size_t>(slots));
  Reader mr(meta_bytes, "table.meta");
  for (Meta& m : meta) {
    m.id = mr.Get<int64_t>();
    m.next_id = mr.Get<int64_t>();
    m.stream = mr.Get<uint64_t>();
    m.episode = mr.Get<uint64_t>();
    m.policy_version = mr.Get<uint64_t>();
    m.step = mr.Get<int32_t>();
    m.has_action = mr.Get<uint8_t>() != 0;
    if (m.id >= inserted || m.next_id >= inserted) {  // ids are insertion numbers
      throw Error(ErrorCode::kCorrupt, "replay table: a record id beyond the inserted count");
    }
    m.n = n_;
  }
  int64_t linked_agents = 0;
  if (const auto it = sections.find("table.counts"); it != sections.end()) {
    if (it->second.size() != static_cast<size_t>(slots) * sizeof(int32_t)) {
      throw Error(ErrorCode::kCorrupt,
                  "replay table: section 'table.counts' does not match its shape");
    }
    Reader cr(it->second, "table.counts");
    for (Meta& m : meta) {
      m.n = cr.Get<int32_t>();
      if (m.id >= 0 && (m.n < min_n_ || m.n > n_)) {
        throw Error(ErrorCode::kInvalidArgument,
                    fmt::format("replay table: a record of {} aircraft; this run has {} to {} "
                                "(env.num_aircraft_min / _max)",
                                m.n, min_n_, n_));
      }
    }
  }
  for (const Meta& m : meta) {
    if (m.id >= 0 && m.next_id >= 0) linked_agents += m.n;
  }
  std::vector<StreamTail> tails;
  Reader tr(Section(sections, "table.tails"), "table.tails");
  while (!tr.at_end()) {
    StreamTail t{};
    t.stream = tr.Get<uint64_t>();
    t.episode = tr.Get<uint64_t>();
    t.step = tr.Get<int32_t>();
    t.id = tr.Get<int64_t>();
    if (t.id < 0 || t.id >= inserted) {
      throw Error(ErrorCode::kCorrupt, "replay table: a stream tail beyond the inserted count");
    }
    tails.push_back(t);
  }
  std::vector<std::unique_ptr<float[]>> chunks;
  for (int64_t first = 0; first < slots; first += kChunk) {
    const int64_t records = std::min(kChunk, capacity_ - first);
    chunks.emplace_back(new float[static_cast<size_t>(records * floats_per_record_)]);
    std::memcpy(chunks.back().get(), floats.data() + static_cast<size_t>(first) * record_bytes,
                static_cast<size_t>(records) * record_bytes);
  }
  inserted_ = inserted;
  linked_ = linked;
  linked_agents_ = linked_agents;
  meta_ = std::move(meta);
  chunks_ = std::move(chunks);
  tails_ = std::move(tails);
}

}  // namespace skysep::replay
