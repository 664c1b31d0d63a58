// The learner's footprint must stay flat over updates. Under jemalloc with page decay off and
// its default extent-fit limit, the relative transformer's learner grew ~3 MB per update
// (common/allocator.cc); this test takes batches the learner's way (the replay service's
// sample, BatchFromWire) and measures the resident set of its own process.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>

#include "learner/batch.h"
#include "learner/sac.h"
#include "replay/service.h"
#include "tests/common/nets/nets_test_util.h"

namespace skysep::learner {
namespace {

double ResidentMb() {
  long pages_total = 0, pages_resident = 0;
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return -1;
  const int n = std::fscanf(f, "%ld %ld", &pages_total, &pages_resident);
  std::fclose(f);
  if (n != 2) return -1;
  return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1e6;
}

TEST(LearnerMemoryTest, RelativeTransformerFootprintStaysFlatOverUpdates) {
  const nets::testing::NetFixture s(pb::REL_TRANSFORMER);
  constexpr int kN = 20, kSteps = 150;
  pb::ReplayConfig rc;
  rc.set_capacity_transitions(1'000'000);
  rc.set_min_size_transitions(1);
  wire::RecordLimits limits;
  limits.num_aircraft = kN;
  limits.episode_steps = kSteps;
  replay::ReplayService service(rc, limits, 7, rc.samples_per_insert());
  std::vector<float> state(kN * wire::kStateFloats);
  for (uint64_t episode = 0; episode < 8; ++episode) {
    pb::StepBatch b;
    for (int t = 0; t <= kSteps; ++t) {
      wire::PackScene(s.Scene(episode * 1000 + static_cast<uint64_t>(t)), state);
      pb::StepRecord* r = b.add_records();
      r->set_episode(episode);
      r->set_step_index(t);
      r->set_num_aircraft(kN);
      r->mutable_state()->Add(state.begin(), state.end());
      if (t < kSteps) {
        for (int k = 0; k < 2 * kN; ++k) r->add_action(0.1f);
        for (int k = 0; k < kN; ++k) r->add_reward(-1.f);
      }
    }
    ASSERT_EQ(service.InsertNow(b), kSteps + 1);
  }
  torch::manual_seed(1);
  Sac sac(pb::LearnerConfig(), s.spec);
  const auto update = [&] {
    const auto w = service.Sample(pb::AGENT_ROWS, 2048, std::chrono::milliseconds(0));
    ASSERT_TRUE(w.has_value());
    sac.Update(BatchFromWire(*w, *s.featurizer).batch);
  };
  for (int i = 0; i < 20; ++i) update();  // warm-up: Adam state, the allocator's caches
  const double before = ResidentMb();
  ASSERT_GT(before, 0);
  constexpr int kUpdates = 100;
  for (int i = 0; i < kUpdates; ++i) update();
  const double growth = ResidentMb() - before;
  std::printf("resident set: %.1f MB after warm-up, %+.1f MB over %d updates\n", before, growth,
              kUpdates);
  // Flat is a few MB; the fault this guards against grew ~300 MB over these updates.
  EXPECT_LT(growth, 60.0) << "the learner's footprint grows with updates";
}

}  // namespace
}  // namespace skysep::learner
