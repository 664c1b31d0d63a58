#include "learner/sac.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "learner/checkpoint.h"
#include "tests/common/nets/nets_test_util.h"

namespace skysep::learner {
namespace {

using nets::testing::NetFixture;

pb::LearnerConfig Config() {
  pb::LearnerConfig c;  // proto2 defaults: the paper's table IV
  return c;
}

Batch FixedBatch(const NetFixture& s, int scenes, uint64_t seed) {
  std::vector<sim::Scene> a, b;
  for (int k = 0; k < scenes; ++k) {
    a.push_back(s.Scene(seed + k));
    b.push_back(s.Scene(seed + 100 + k));
  }
  Batch batch;
  batch.obs = s.featurizer->AllAircraft(a);
  batch.next_obs = s.featurizer->AllAircraft(b);
  const int64_t r = batch.obs.rows();
  torch::manual_seed(seed);
  batch.action = torch::rand({r, 2}) * 2 - 1;
  batch.reward = -torch::rand({r, 1});
  batch.not_done = torch::ones({r, 1});
  return batch;
}

TEST(SacTest, AlphaRisesWhenEntropyIsBelowTarget) {
  const NetFixture s(pb::REL_FNN);
  torch::manual_seed(1);
  Sac sac(Config(), s.spec);
  // The initial policy is almost deterministic (sigma ~ e^-9): entropy far below -2.
  const UpdateMetrics m = sac.Update(FixedBatch(s, 4, 1));
  EXPECT_LT(m.entropy, -2.0);
  EXPECT_GT(m.alpha, 1.0);
}

TEST(SacTest, AlphaFallsWhenEntropyIsAboveTarget) {
  const NetFixture s(pb::REL_FNN);
  torch::manual_seed(1);
  pb::LearnerConfig c = Config();
  c.set_target_entropy(-100.0);
  Sac sac(c, s.spec);
  const UpdateMetrics m = sac.Update(FixedBatch(s, 4, 1));
  EXPECT_GT(m.entropy, -100.0);
  EXPECT_LT(m.alpha, 1.0);
}

TEST(SacTest, PolyakMovesTargetTowardsSourceByTau) {
  torch::nn::Linear a(3, 2), b(3, 2);
  const auto wa = a->weight.clone(), wb = b->weight.clone();
  PolyakUpdate(*a, *b, 0.25);
  EXPECT_TRUE(torch::allclose(a->weight, 0.75 * wa + 0.25 * wb));
  HardUpdate(*a, *b);
  EXPECT_TRUE(torch::equal(a->weight, b->weight));
}

TEST(SacTest, CriticLossFallsOnAFixedBatch) {
  for (pb::Architecture arch : {pb::REL_FNN, pb::ABS_TRANSFORMER, pb::REL_TRANSFORMER}) {
    const NetFixture s(arch);
    torch::manual_seed(2);
    Sac sac(Config(), s.spec);
    const Batch batch = FixedBatch(s, 2, 3);
    const double first = sac.Update(batch).critic_loss;
    double last = first;
    for (int k = 0; k < 60; ++k) last = sac.Update(batch).critic_loss;
    EXPECT_LT(last, 0.5 * first) << nets::ArchitectureName(arch);
    EXPECT_EQ(sac.updates(), 61);
  }
}

TEST(WeightsTest, ExportImportRoundTripsAndRefusesMismatches) {
  const NetFixture s(pb::REL_TRANSFORMER);
  torch::manual_seed(4);
  nets::Actor a(s.spec), b(s.spec);
  const std::string blob = nets::ExportActorWeights(a, 17);
  EXPECT_EQ(nets::ImportActorWeights(blob, &b), 17u);
  for (const auto& p : a->named_parameters()) {
    EXPECT_TRUE(torch::equal(p.value(), b->named_parameters()[p.key()])) << p.key();
  }
  nets::Actor other(NetFixture(pb::REL_FNN).spec);
  try {
    nets::ImportActorWeights(blob, &other);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("architecture=rel-transformer"), std::string::npos);
  }
  std::string damaged = blob;
  damaged[damaged.size() / 2] ^= 0x40;
  try {
    nets::ImportActorWeights(damaged, &b);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kCorrupt);
  }
}

}  // namespace
}  // namespace skysep::learner
