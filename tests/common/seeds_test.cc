#include "common/seeds.h"

#include <set>
#include <string>

#include <gtest/gtest.h>

namespace skysep::seeds {
namespace {

// The derivations every committed run was made with: a change here changes every run's numbers
// (and the results of docs/results/ would no longer be reproduced by their commands).
TEST(SeedsTest, TheDerivationsAreTheOnesTheCommittedRunsUsed) {
  EXPECT_EQ(Env(1, 0, 0), 1u);
  EXPECT_EQ(Env(1, 2, 3), 1u + 2u * 1000003u + 3u);
  EXPECT_EQ(ActorTorch(1, 0), 1u ^ 0x5eed5eed5eed5eedULL);
  EXPECT_EQ(ActorTorch(7, 1), (7u + 1000003u) ^ 0x5eed5eed5eed5eedULL);
  EXPECT_EQ(LearnerTorch(42), 42u);
  EXPECT_EQ(LearnerRankNoise(42, 1), 42u ^ 0x9E3779B97F4A7C15ULL);
  EXPECT_EQ(ReplaySampling(1), 1u ^ 0x7e7e7e7e7e7e7e7eULL);
  EXPECT_EQ(EvalPolicy(1000), 1000u ^ 0x5eed5eed5eed5eedULL);
  EXPECT_EQ(Stress(1000, 3), (1000u ^ 0x57e55c0d57e55c0dULL) + 3 * 0x9E3779B97F4A7C15ULL);
}

// Within one run (seeds 1-50, 4 actors of 8 envs, 4 learner ranks) no two streams of the same
// generator share a seed: skysep's own (sim::Rng: the envs, the replay's sampling) and torch's
// (the actors', the learner's and its ranks'). Across the two a seed may repeat (env 0 of actor
// 0 and the learner's torch both take run.seed): different generators, unrelated streams.
TEST(SeedsTest, NoTwoStreamsOfOneGeneratorShareASeed) {
  for (uint64_t run = 1; run <= 50; ++run) {
    std::set<uint64_t> sim_rng, torch_rng;
    int sim_streams = 0, torch_streams = 0;
    const auto add = [&](std::set<uint64_t>* seen, int* n, uint64_t s, const std::string& what) {
      ++*n;
      EXPECT_TRUE(seen->insert(s).second) << "run seed " << run << ": " << what;
    };
    for (uint64_t a = 0; a < 4; ++a) {
      for (uint64_t e = 0; e < 8; ++e) add(&sim_rng, &sim_streams, Env(run, a, e), "env");
      add(&torch_rng, &torch_streams, ActorTorch(run, a), "actor torch");
    }
    add(&sim_rng, &sim_streams, ReplaySampling(run), "replay sampling");
    add(&torch_rng, &torch_streams, LearnerTorch(run), "learner torch");
    for (int r = 1; r < 4; ++r) add(&torch_rng, &torch_streams, LearnerRankNoise(run, r), "rank");
    EXPECT_EQ(static_cast<int>(sim_rng.size()), sim_streams);
    EXPECT_EQ(static_cast<int>(torch_rng.size()), torch_streams);
  }
}

}  // namespace
}  // namespace skysep::seeds
