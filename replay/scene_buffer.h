// The replay table: each joint step's scene stored once, transitions linked to the next
// record of the same stream, so next states are not stored twice. Torch-free.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/checkpoint_file.h"
#include "common/sim/rng.h"
#include "common/sim/scene.h"
#include "common/step_codec.h"

namespace skysep::replay {

using wire::kStateFloats;
using wire::StepRecordView;

// A sampled transition: (record, aircraft), aircraft = -1 for a whole joint step.
struct SampleRef {
  int64_t slot;
  int32_t agent;
};

// Not thread-safe: the replay service guards it with its own lock.
class SceneBuffer {
 public:
  // Capacity in agent transitions; records hold up to num_aircraft aircraft each (mixed
  // traffic: fewer, down to min_aircraft; a slot holds the largest). Memory is allocated in
  // chunks as the buffer fills.
  SceneBuffer(int64_t capacity_transitions, int num_aircraft, int min_aircraft = 0);

  // Stores a record and links it as the next state of the stream's previous record when that
  // is step_index - 1 of the same episode. Returns false (storing nothing) when the record
  // breaks wire::CheckShape or has more aircraft than a slot (or fewer than min_aircraft).
  bool Insert(const StepRecordView& record);

  // Uniform over stored transitions (records with actions whose next state is still held):
  // joint steps uniform over records, agent rows uniform over aircraft transitions (a record
  // of n aircraft is picked with weight n). Empty until a transition exists.
  std::vector<SampleRef> SampleJointSteps(int count, sim::Rng* rng) const;
  std::vector<SampleRef> SampleAgentRows(int count, sim::Rng* rng) const;

  // The scene of a record and of its next state, unpacked and as stored (wire layout).
  void ReadScene(int64_t slot, sim::Scene* out) const;
  void ReadNextScene(int64_t slot, sim::Scene* out) const;
  std::span<const float> State(int64_t slot) const;
  std::span<const float> NextState(int64_t slot) const;
  std::span<const float> Action(int64_t slot) const;
  std::span<const float> Reward(int64_t slot) const;
  uint64_t PolicyVersion(int64_t slot) const;

  int num_aircraft() const { return n_; }  // the largest record
  int min_aircraft() const { return min_n_; }
  int RecordAircraft(int64_t slot) const;
  int64_t capacity_records() const { return capacity_; }
  int64_t records() const { return std::min(inserted_, capacity_); }
  int64_t inserted_records() const { return inserted_; }
  // Agent transitions currently sampleable (the aircraft of records with a held next state).
  int64_t transitions() const;
  // Bytes allocated for records.
  int64_t allocated_bytes() const;

  // The whole table (records, links, stream tails) as named byte sections, and back. Restore
  // throws Error(kInvalidArgument) when the saved table has another aircraft count or capacity,
  // and Error(kCorrupt) when the sections are inconsistent; the buffer is unchanged then.
  void Save(Sections* sections) const;
  void Restore(const Sections& sections);
  // As Save, with the records (nearly all of a table's bytes) as views of this buffer's memory,
  // valid until it next changes: `small` gets the other sections.
  void Save(Sections* small, SectionPieces* records) const;
  void Restore(const SectionViews& sections);

 private:
  struct Meta {
    int64_t id = -1;       // insertion number; slot = id % capacity
    int64_t next_id = -1;  // id of the next state's record, -1 until it arrives
    uint64_t stream = 0, episode = 0, policy_version = 0;
    int32_t step = 0;
    int32_t n = 0;  // aircraft in this record
    bool has_action = false;
  };
  float* Floats(int64_t slot) const;
  bool IsTransition(int64_t slot) const;
  int64_t Pick(sim::Rng* rng) const;

  int n_;
  int min_n_;
  int64_t capacity_;
  int64_t floats_per_record_;
  int64_t inserted_ = 0;
  int64_t linked_ = 0;         // records with a linked next state (some may be overwritten)
  int64_t linked_agents_ = 0;  // their aircraft
  static constexpr int64_t kChunk = 4096;
  std::vector<std::unique_ptr<float[]>> chunks_;
  std::vector<Meta> meta_;
  struct StreamTail {
    uint64_t stream, episode;
    int32_t step;
    int64_t id;
  };
  std::vector<StreamTail> tails_;
};

}  // namespace skysep::replay
