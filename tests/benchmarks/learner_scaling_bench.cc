// Data-parallel learners on this machine (issue #15): the SAC update of one learner against
// one rank of K (run K of these at once, one per rank), and the all-reduce's cost per call and
// per byte between two ranks. Not Google Benchmark: ranks must run the same updates in lock
// step. tests/benchmarks/learner_scaling_bench.sh runs the comparison.
//
//   learner_scaling_bench --arch rel-transformer --precision fp32 --threads 2 --updates 8
//   learner_scaling_bench ... --threads 1 --ranks 2 --rank R --port P
//   learner_scaling_bench --sweep --rank R --port P        # all-reduce, 2 ranks
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <torch/torch.h>

#include "common/error.h"
#include "common/nets/networks.h"
#include "common/torch_runtime.h"
#include "learner/batch_source.h"
#include "learner/gloo_group.h"
#include "learner/speed.h"

namespace {

using namespace skysep;
using Clock = std::chrono::steady_clock;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

pb::Architecture ParseArch(const std::string& s) {
  for (pb::Architecture a : {pb::ABS_FNN, pb::REL_FNN, pb::ABS_TRANSFORMER, pb::REL_TRANSFORMER}) {
    if (s == nets::ArchitectureName(a)) return a;
  }
  std::fprintf(stderr, "unknown --arch '%s'\n", s.c_str());
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string arch = "rel-transformer", precision = "fp32";
  int threads = 2, updates = 8, ranks = 1, rank = 0, port = 0, batch = 2048;
  bool sweep = false;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    const auto next = [&] { return k + 1 < argc ? std::string(argv[++k]) : std::string(); };
    if (a == "--arch")
      arch = next();
    else if (a == "--precision")
      precision = next();
    else if (a == "--threads")
      threads = std::stoi(next());
    else if (a == "--updates")
      updates = std::stoi(next());
    else if (a == "--ranks")
      ranks = std::stoi(next());
    else if (a == "--rank")
      rank = std::stoi(next());
    else if (a == "--port")
      port = std::stoi(next());
    else if (a == "--batch")
      batch = std::stoi(next());
    else if (a == "--sweep")
      sweep = true;
    else {
      std::fprintf(stderr, "unknown argument '%s' (see the file's header)\n", a.c_str());
      return 2;
    }
  }
  SetTorchThreads(threads);
  try {
    std::unique_ptr<learner::GlooGroup> group;
    if (sweep) ranks = 2;
    if (ranks > 1) {
      learner::GlooOptions o;
      o.rank = rank;
      o.size = ranks;
      o.timeout = std::chrono::seconds(600);
      // The ranks meet at c10d's TCPStore on loopback here: the benchmark measures Gloo, not
      // the run's rendezvous (skysep's learners meet over the bus: learner/bus_store.h).
      c10d::TCPStoreOptions so;
      so.port = static_cast<uint16_t>(port);
      so.isServer = rank == 0;
      so.numWorkers = static_cast<size_t>(ranks);
      so.timeout = o.timeout;
      group = std::make_unique<learner::GlooGroup>(
          o, c10::make_intrusive<c10d::TCPStore>("127.0.0.1", so));
    }
    if (sweep) {
      // Median time of one all-reduce per size, after warm-up calls.
      for (int64_t n : {1, 16, 256, 4096, 65536, 262144, 1048576, 4194304}) {
        auto t = torch::ones({n});
        std::vector<double> ms;
        const int reps = n >= 1048576 ? 10 : 50;
        for (int k = 0; k < reps + 3; ++k) {
          const auto t0 = Clock::now();
          group->AllReduceSum(t);
          if (k >= 3)
            ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        }
        if (rank == 0) {
          std::printf("allreduce ranks=2 bytes=%lld median_ms=%.4f\n",
                      static_cast<long long>(n * 4), Median(ms));
        }
      }
      return 0;
    }
    const int share = learner::BatchShare(batch, ranks, rank);
    learner::UpdateBench bench(ParseArch(arch), pb::JOINT_STEPS, precision == "bf16", share);
    if (group) bench.set_collective(group.get());
    bench.Update();  // warm-up: allocator, Adam state
    const auto before = group ? group->stats() : learner::Collective::Stats{};
    std::vector<double> ms;
    for (int k = 0; k < updates; ++k) {
      const auto t0 = Clock::now();
      bench.Update();
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    const auto after = group ? group->stats() : learner::Collective::Stats{};
    std::printf(
        "update arch=%s precision=%s ranks=%d rank=%d threads=%d joint_steps=%d "
        "median_ms=%.1f updates_per_s=%.3f collective_ms=%.2f collective_bytes=%lld "
        "collective_calls=%.0f\n",
        arch.c_str(), precision.c_str(), ranks, rank, threads, share, Median(ms),
        1000.0 / Median(ms), (after.seconds - before.seconds) * 1000 / updates,
        static_cast<long long>((after.bytes - before.bytes) / updates),
        static_cast<double>(after.calls - before.calls) / updates);
  } catch (const Error& e) {
    std::fprintf(stderr, "learner_scaling_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
