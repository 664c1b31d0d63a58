#include "replay/scene_buffer.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "common/error.h"
#include "replay/table_file.h"

namespace skysep::replay {
namespace {

// Inserts one episode of `steps` transitions of `n` aircraft on `stream`: `state` with its x of
// aircraft 0 raised by `x_per_step` each step, then a final state.
void InsertSteps(SceneBuffer* b, uint64_t stream, uint64_t episode, int n, int steps,
                 std::vector<float> state, const std::vector<float>& action,
                 const std::vector<float>& reward, float x_per_step) {
  for (int t = 0; t <= steps; ++t) {
    StepRecordView r;
    r.stream = stream;
    r.episode = episode;
    r.step_index = t;
    r.num_aircraft = n;
    r.state = state;
    if (t < steps) {
      r.action = action;
      r.reward = reward;
    }
    ASSERT_TRUE(b->Insert(r));
    state[0] += x_per_step;
  }
}

// 2 aircraft; state x = a tag + the step.
void InsertEpisode(SceneBuffer* b, uint64_t stream, uint64_t episode, int steps, float tag) {
  std::vector<float> state(2 * kStateFloats);
  state[0] = tag;
  InsertSteps(b, stream, episode, 2, steps, state, std::vector<float>(4, 0.5f),
              std::vector<float>(2, -1.f), 1.f);
}

// `n` aircraft; state x of aircraft i = tag + i, reward of aircraft i = -i, every step.
void InsertSized(SceneBuffer* b, uint64_t stream, uint64_t episode, int n, int steps, float tag) {
  std::vector<float> state(static_cast<size_t>(n * kStateFloats)), reward(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    state[static_cast<size_t>(i * kStateFloats)] = tag + static_cast<float>(i);
    reward[static_cast<size_t>(i)] = -static_cast<float>(i);
  }
  InsertSteps(b, stream, episode, n, steps, state,
              std::vector<float>(static_cast<size_t>(2 * n), 0.5f), reward, 0.f);
}

TEST(SceneBufferTest, MixedTrafficStoresEachRecordsOwnCount) {
  SceneBuffer b(10000, 6, 2);
  InsertSized(&b, 0, 0, 2, 10, 100.f);  // 10 transitions of 2 aircraft
  InsertSized(&b, 1, 0, 6, 10, 200.f);  // 10 of 6
  EXPECT_EQ(b.transitions(), 10 * 2 + 10 * 6);
  std::vector<float> big(7 * kStateFloats);
  EXPECT_FALSE(b.Insert({3, 0, 0, 7, big, {}, {}, 0}));  // above the largest count
  EXPECT_FALSE(
      b.Insert({3, 0, 0, 1, {big.data(), kStateFloats}, {}, {}, 0}));  // below the smallest
  // Agent rows are uniform over aircraft transitions: 60 of the 80 belong to 6-aircraft records.
  sim::Rng rng(3);
  const auto rows = b.SampleAgentRows(8000, &rng);
  ASSERT_EQ(rows.size(), 8000u);
  int six = 0;
  for (const auto& ref : rows) {
    const int n = b.RecordAircraft(ref.slot);
    ASSERT_LT(ref.agent, n);
    sim::Scene s, next;
    b.ReadScene(ref.slot, &s);
    b.ReadNextScene(ref.slot, &next);
    ASSERT_EQ(s.num_aircraft(), n);
    ASSERT_EQ(next.num_aircraft(), n);
    EXPECT_EQ(b.Action(ref.slot).size(), static_cast<size_t>(2 * n));
    EXPECT_FLOAT_EQ(b.Reward(ref.slot)[static_cast<size_t>(n - 1)], -static_cast<float>(n - 1));
    six += n == 6;
  }
  EXPECT_NEAR(six / 8000.0, 0.75, 0.02);
  // Joint steps are uniform over records: half of each.
  int six_joint = 0;
  for (const auto& ref : b.SampleJointSteps(4000, &rng))
    six_joint += b.RecordAircraft(ref.slot) == 6;
  EXPECT_NEAR(six_joint / 4000.0, 0.5, 0.03);
  // The counts survive a save and restore; a run with a narrower range refuses the table.
  Sections sections;
  b.Save(&sections);
  SceneBuffer back(10000, 6, 2);
  back.Restore(sections);
  EXPECT_EQ(back.transitions(), b.transitions());
  sim::Scene s;
  back.ReadScene(rows[0].slot, &s);
  EXPECT_EQ(s.num_aircraft(), b.RecordAircraft(rows[0].slot));
  SceneBuffer narrow(10000, 6, 4);
  EXPECT_THROW(narrow.Restore(sections), Error);
  Sections cut = sections;
  cut["table.counts"].resize(cut["table.counts"].size() - 1);  // a damaged counts section
  SceneBuffer damaged(10000, 6, 2);
  EXPECT_THROW(damaged.Restore(cut), Error);
  EXPECT_EQ(damaged.transitions(), 0);  // unchanged
}

TEST(SceneBufferTest, ATableSavedBeforeMixedTrafficRestores) {
  SceneBuffer b(1000, 2);
  InsertEpisode(&b, 0, 0, 3, 100.f);
  Sections sections;
  b.Save(&sections);
  sections.erase("table.counts");  // what a table of the earlier format holds
  SceneBuffer back(1000, 2);
  back.Restore(sections);
  EXPECT_EQ(back.transitions(), 3 * 2);
  EXPECT_EQ(back.RecordAircraft(0), 2);
}

TEST(SceneBufferTest, LinksNextStatesWithoutStoringThemTwice) {
  SceneBuffer b(1000, 2);
  InsertEpisode(&b, 0, 0, 3, 100.f);
  EXPECT_EQ(b.records(), 4);  // 3 transitions + the final state
  EXPECT_EQ(b.transitions(), 3 * 2);
  sim::Rng rng(1);
  for (const auto& ref : b.SampleJointSteps(50, &rng)) {
    sim::Scene s, next;
    b.ReadScene(ref.slot, &s);
    b.ReadNextScene(ref.slot, &next);
    EXPECT_DOUBLE_EQ(next.x[0], s.x[0] + 1);
    EXPECT_LT(s.x[0], 103.0) << "the final state is never sampled as a transition";
  }
}

TEST(SceneBufferTest, InterleavedStreamsLinkWithinTheirOwnStream) {
  SceneBuffer b(1000, 2);
  std::vector<float> state(2 * kStateFloats), action(4), reward(2);
  for (int t = 0; t < 5; ++t) {
    for (uint64_t stream : {7u, 9u}) {
      state[0] = static_cast<float>(stream * 100 + t);
      StepRecordView r{stream, 0, t, 2, state, action, reward, 0};
      ASSERT_TRUE(b.Insert(r));
    }
  }
  sim::Rng rng(2);
  for (const auto& ref : b.SampleJointSteps(100, &rng)) {
    sim::Scene s, next;
    b.ReadScene(ref.slot, &s);
    b.ReadNextScene(ref.slot, &next);
    EXPECT_DOUBLE_EQ(next.x[0], s.x[0] + 1);
  }
}

TEST(SceneBufferTest, AGapBreaksTheLink) {
  SceneBuffer b(1000, 2);
  std::vector<float> state(2 * kStateFloats), action(4), reward(2);
  for (int t : {0, 1, 3}) {  // step 2 was lost
    StepRecordView r{1, 0, t, 2, state, action, reward, 0};
    b.Insert(r);
  }
  EXPECT_EQ(b.transitions(), 2);  // only 0 -> 1
}

TEST(SceneBufferTest, WrapsAroundAtCapacity) {
  SceneBuffer b(10 * 2, 2);  // 10 records
  EXPECT_EQ(b.capacity_records(), 10);
  for (uint64_t e = 0; e < 5; ++e) InsertEpisode(&b, 0, e, 4, 1000.f * e);
  EXPECT_EQ(b.inserted_records(), 25);
  EXPECT_EQ(b.records(), 10);
  sim::Rng rng(3);
  for (const auto& ref : b.SampleJointSteps(200, &rng)) {
    sim::Scene s;
    b.ReadScene(ref.slot, &s);
    EXPECT_GE(s.x[0], 3000.0) << "only the two newest episodes remain";
  }
}

TEST(SceneBufferTest, RejectsRecordsOfTheWrongShape) {
  SceneBuffer b(100, 2);
  std::vector<float> state(3 * kStateFloats);
  StepRecordView r{0, 0, 0, 3, state, {}, {}, 0};
  EXPECT_FALSE(b.Insert(r));
  EXPECT_EQ(b.inserted_records(), 0);
}

TEST(SceneBufferTest, SamplingIsUniform) {
  const int kEpisodes = 50, kSteps = 20;
  SceneBuffer u(100000, 2);
  for (int e = 0; e < kEpisodes; ++e) InsertEpisode(&u, 0, e, kSteps, 0.f);
  sim::Rng rng(42);
  std::vector<int> hits(static_cast<size_t>(u.records()), 0);
  const int draws = 200000;
  for (const auto& ref : u.SampleJointSteps(draws, &rng)) ++hits[static_cast<size_t>(ref.slot)];
  // Chi-square over the 1000 transition slots (final states must get no hit).
  double chi2 = 0;
  const double expect = static_cast<double>(draws) / (kEpisodes * kSteps);
  int cells = 0;
  for (size_t slot = 0; slot < hits.size(); ++slot) {
    if (slot % (kSteps + 1) == kSteps) {
      EXPECT_EQ(hits[slot], 0);
      continue;
    }
    chi2 += (hits[slot] - expect) * (hits[slot] - expect) / expect;
    ++cells;
  }
  // 999 degrees of freedom: mean 999, sd ~44.7; 1200 is ~4.5 sd.
  EXPECT_EQ(cells, 1000);
  EXPECT_LT(chi2, 1200.0);
  EXPECT_GT(chi2, 800.0);
  // Agent rows cover both aircraft evenly.
  int first = 0;
  for (const auto& ref : u.SampleAgentRows(20000, &rng)) first += ref.agent == 0;
  EXPECT_NEAR(first / 20000.0, 0.5, 0.02);
}

TEST(SceneBufferTest, MemoryPerJointStepAtTwentyAircraft) {
  SceneBuffer b(20000000, 20);
  std::vector<float> state(20 * kStateFloats), action(40), reward(20);
  for (int t = 0; t < 5000; ++t) {
    StepRecordView r{0, 0, t, 20, state, action, reward, 0};
    b.Insert(r);
  }
  // 20 aircraft x 9 floats = 720 bytes of data per joint step, allocated in 4096-record chunks.
  const double per_record = static_cast<double>(b.allocated_bytes()) / 8192;
  EXPECT_LT(per_record, 800.0);
  EXPECT_GT(per_record, 720.0);
  // At full default capacity (1e6 joint steps) that is under 2 GB.
  EXPECT_LT(per_record * b.capacity_records(), 2e9);
}

TEST(SceneBufferTest, SavedTableRestoresRecordsLinksAndStreams) {
  SceneBuffer a(10 * 2, 2);  // 10 records: wraps
  for (uint64_t e = 0; e < 3; ++e) InsertEpisode(&a, 0, e, 4, 1000.f * e);
  // An episode under way on a second stream: steps 0-2 stored, step 3 arrives after the restore.
  std::vector<float> state(2 * kStateFloats, 7.f), action(4, 0.25f), reward(2, -2.f);
  for (int t = 0; t < 3; ++t) {
    ASSERT_TRUE(a.Insert({1, 5, t, 2, state, action, reward, 9}));
  }
  Sections saved;
  a.Save(&saved);
  SceneBuffer b(10 * 2, 2);
  b.Restore(saved);
  EXPECT_EQ(b.inserted_records(), a.inserted_records());
  EXPECT_EQ(b.records(), a.records());
  EXPECT_EQ(b.transitions(), a.transitions());
  sim::Rng ra(5), rb(5);
  const auto sa = a.SampleAgentRows(50, &ra), sb = b.SampleAgentRows(50, &rb);
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t k = 0; k < sa.size(); ++k) {
    EXPECT_EQ(sa[k].slot, sb[k].slot);
    sim::Scene x, y;
    a.ReadNextScene(sa[k].slot, &x);
    b.ReadNextScene(sb[k].slot, &y);
    EXPECT_TRUE((x.x == y.x).all());
    EXPECT_EQ(a.PolicyVersion(sa[k].slot), b.PolicyVersion(sb[k].slot));
  }
  // The stream under way links on in both.
  ASSERT_TRUE(a.Insert({1, 5, 3, 2, state, action, reward, 9}));
  ASSERT_TRUE(b.Insert({1, 5, 3, 2, state, action, reward, 9}));
  EXPECT_EQ(b.transitions(), a.transitions());
}

TEST(SceneBufferTest, RestoreRefusesAnotherShapeOrDamagedSections) {
  SceneBuffer a(100, 2);
  InsertEpisode(&a, 0, 0, 4, 0.f);
  Sections saved;
  a.Save(&saved);
  SceneBuffer other_n(100, 4);
  try {
    other_n.Restore(saved);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("saved with 2 aircraft"), std::string::npos) << e.what();
  }
  SceneBuffer other_capacity(200, 2);
  EXPECT_THROW(other_capacity.Restore(saved), Error);
  Sections damaged = saved;
  damaged["table.meta"].resize(damaged["table.meta"].size() - 3);
  SceneBuffer b(100, 2);
  InsertEpisode(&b, 0, 0, 2, 0.f);
  try {
    b.Restore(damaged);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kCorrupt);
  }
  EXPECT_EQ(b.inserted_records(), 3) << "a refused restore leaves the buffer as it was";
  damaged = saved;
  damaged.erase("table.tails");
  EXPECT_THROW(b.Restore(damaged), Error);
}

TEST(SceneBufferTest, TableFileRoundTripsAndRefusesADamagedFile) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("skysep_table_" + std::to_string(::getpid()) + ".skyrt"))
                               .string();
  SceneBuffer a(100, 2);
  InsertEpisode(&a, 0, 0, 4, 0.f);
  WriteTableFile(path, a, {{"owner.count", "42"}});
  SceneBuffer b(100, 2);
  const Sections extra = ReadTableFile(path, &b);
  EXPECT_EQ(extra.size(), 1u);
  EXPECT_EQ(extra.at("owner.count"), "42");
  EXPECT_EQ(b.transitions(), a.transitions());
  std::string bytes = ReadFile(path);
  bytes[bytes.size() / 2] ^= 0x10;
  WriteFileAtomic(path, bytes);
  SceneBuffer c(100, 2);
  try {
    ReadTableFile(path, &c);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kCorrupt);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

double ResidentMb() {
  long total = 0, resident = 0;
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return -1;
  const int n = std::fscanf(f, "%ld %ld", &total, &resident);
  std::fclose(f);
  return n == 2 ? static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1e6
                : -1;
}

// Saving and restoring a table must not copy it in memory: with page decay off (common/
// allocator.cc) a copy stays in the footprint, and a replay service that snapshotted a table
// through two copies (its sections, then the packed file) grew by twice the table at its
// first snapshot.
TEST(SceneBufferTest, SavingAndRestoringATableCopyItNoTimeInMemory) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("skysep_table_mem_" + std::to_string(::getpid()) + ".skyrt"))
                               .string();
  constexpr int kN = 20;
  constexpr int64_t kCapacity = 4'000'000;  // transitions: 200,000 records of 20 aircraft
  SceneBuffer a(kCapacity, kN);
  for (uint64_t e = 0; a.allocated_bytes() < 96'000'000; ++e) {
    ASSERT_LT(a.inserted_records(), kCapacity / kN) << "the table fills before 96 MB";
    InsertSized(&a, 0, e, kN, 150, 1.f);
  }
  const double table_mb = static_cast<double>(a.allocated_bytes()) / 1e6;
  const double before = ResidentMb();
  ASSERT_GT(before, 0);
  WriteTableFile(path, a, {{"owner.count", "1"}});
  const double after_save = ResidentMb();
  EXPECT_LT(after_save - before, 0.2 * table_mb)
      << "saving a " << table_mb << " MB table grew the footprint from " << before << " to "
      << after_save << " MB";
  {
    SceneBuffer b(kCapacity, kN);
    ReadTableFile(path, &b);
    EXPECT_EQ(b.transitions(), a.transitions());
    const double after_restore = ResidentMb();
    EXPECT_LT(after_restore - after_save, 1.2 * table_mb)
        << "restoring a " << table_mb << " MB table (held once by the new buffer) grew the "
        << "footprint from " << after_save << " to " << after_restore << " MB";
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace skysep::replay
