// Memory of the replay service at full default capacity (issue #5's target: at most 2 GB
// resident for 20,000,000 agent transitions = 1,000,000 joint steps at 20 aircraft). Fills a
// ReplayService through the same InsertNow path the `skysep replay` process uses, with step
// batches as actors send them (4 envs, 150-step episodes, final states included), past capacity
// so the table wraps, then samples a batch of each kind; prints the process's resident memory
// (VmRSS, VmHWM) against the table's own count.
// With a path, it also times saving the table to it and restoring it into a second service
// (the resume of a run).
//   replay_memory_bench [JOINT_STEPS_TO_INSERT [TABLE_PATH]]   (default 1,100,000)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "proto/config.pb.h"
#include "replay/service.h"

namespace {

// A field of /proc/self/status in bytes (e.g. "VmRSS").
double StatusBytes(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string k;
  while (in >> k) {
    if (k == key + ":") {
      double kb = 0;
      in >> kb;
      return kb * 1024;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace skysep;
  const int64_t joint_steps = argc > 1 ? std::atoll(argv[1]) : 1'100'000;
  pb::ReplayConfig rc;  // defaults: 20,000,000 transitions
  rc.set_samples_per_insert(0);
  wire::RecordLimits limits;  // 20 aircraft, 150-step episodes
  const double rss0 = StatusBytes("VmRSS");
  replay::ReplayService service(rc, limits, 1, rc.samples_per_insert());
  const int n = limits.num_aircraft, envs = 4;
  pb::StepBatch b;
  for (int e = 0; e < envs; ++e) {
    pb::StepRecord* r = b.add_records();
    r->set_env_id(e);
    r->set_num_aircraft(n);
    for (int i = 0; i < n; ++i) {  // x, y, track, speed, target x, target y
      for (float v : {1000.0f * i, -500.0f * i, 1.5f, 220.0f, 9000.0f, 4000.0f}) r->add_state(v);
    }
    for (int k = 0; k < 2 * n; ++k) r->add_action(0.1f);
    for (int k = 0; k < n; ++k) r->add_reward(-0.05f);
  }
  const auto t0 = std::chrono::steady_clock::now();
  int64_t stored = 0, episode = 0, step = 0;
  while (stored < joint_steps) {
    for (auto& r : *b.mutable_records()) {
      r.set_episode(static_cast<uint64_t>(episode));
      r.set_step_index(static_cast<int32_t>(step));
    }
    const int got = service.InsertNow(b);
    if (got == 0) {
      std::fprintf(stderr, "replay_memory_bench: the service refused the records\n");
      return 1;
    }
    stored += got;
    if (++step == limits.episode_steps) {  // the final states of the 4 episodes
      pb::StepBatch last = b;
      for (auto& r : *last.mutable_records()) {
        r.set_step_index(static_cast<int32_t>(step));
        r.clear_action();
        r.clear_reward();
      }
      stored += service.InsertNow(last);
      step = 0;
      ++episode;
    }
  }
  const double fill_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto joint = service.Sample(pb::JOINT_STEPS, 2048, std::chrono::milliseconds(100));
  const auto rows = service.Sample(pb::AGENT_ROWS, 2048, std::chrono::milliseconds(100));
  const pb::ReplayStatus s = service.Status();
  std::printf(
      "inserted %lld records (%lld joint steps per env stream x %d envs) in %.1f s "
      "(%.0f records/s)\n",
      static_cast<long long>(stored), static_cast<long long>(stored / envs), envs, fill_s,
      stored / fill_s);
  std::printf(
      "table: %lld sampleable agent transitions of capacity %lld; table memory %.3f GB "
      "(%.0f B per joint step)\n",
      static_cast<long long>(s.transitions()), static_cast<long long>(s.capacity_transitions()),
      s.resident_bytes() / 1e9,
      s.resident_bytes() / (static_cast<double>(s.capacity_transitions()) / n));
  std::printf(
      "process resident: VmRSS %.3f GB (%.3f GB before the table), peak VmHWM %.3f GB; "
      "target <= 2 GB: %s\n",
      StatusBytes("VmRSS") / 1e9, rss0 / 1e9, StatusBytes("VmHWM") / 1e9,
      StatusBytes("VmHWM") <= 2e9 ? "met" : "MISSED");
  std::printf("samples: joint %s (%d states), rows %s (%d states)\n", joint ? "ok" : "none",
              joint ? joint->states_size() : 0, rows ? "ok" : "none",
              rows ? rows->states_size() : 0);
  if (argc > 2) {
    const std::string path = argv[2];
    const auto t1 = std::chrono::steady_clock::now();
    service.Save(path);
    const auto t2 = std::chrono::steady_clock::now();
    replay::ReplayService restored(rc, limits, 2, rc.samples_per_insert());
    const int64_t got = restored.Restore(path);
    const auto t3 = std::chrono::steady_clock::now();
    const double gb = static_cast<double>(std::filesystem::file_size(path)) / 1e9;
    const double save_s = std::chrono::duration<double>(t2 - t1).count();
    const double restore_s = std::chrono::duration<double>(t3 - t2).count();
    std::printf(
        "table file: %.3f GB; saved in %.2f s (%.2f GB/s), restored in %.2f s (%.2f GB/s), "
        "%lld transitions back; peak VmHWM with both tables %.3f GB\n",
        gb, save_s, gb / save_s, restore_s, gb / restore_s, static_cast<long long>(got),
        StatusBytes("VmHWM") / 1e9);
    std::filesystem::remove(path);
  }
  return 0;
}
