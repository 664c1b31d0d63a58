#include "learner/sac.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "common/checkpoint_file.h"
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

// One update from the same weights, batch and noise in fp32 and in bf16.
TEST(SacTest, Bf16UpdateMatchesFp32WithinTolerances) {
  for (pb::Architecture arch : {pb::ABS_FNN, pb::REL_FNN, pb::ABS_TRANSFORMER, pb::REL_TRANSFORMER}) {
    const NetFixture s(arch);
    const Batch batch = FixedBatch(s, 8, 7);
    nets::PrecisionChoice fp32, bf16;
    bf16.bf16 = true;
    torch::manual_seed(9);
    Sac a(Config(), s.spec, fp32);
    torch::manual_seed(9);
    Sac b(Config(), s.spec, bf16);
    torch::manual_seed(10);
    const UpdateMetrics ma = a.Update(batch);
    torch::manual_seed(10);
    const UpdateMetrics mb = b.Update(batch);
    const auto rel = [](double x, double y) { return std::abs(x - y) / std::max(std::abs(x), 1e-9); };
    const char* name = nets::ArchitectureName(arch);
    std::printf("%s fp32/bf16: q %.6g/%.6g critic %.6g/%.6g actor %.6g/%.6g grad c %.6g/%.6g a %.6g/%.6g alpha %.8g/%.8g\n",
                name, ma.q_mean, mb.q_mean, ma.critic_loss, mb.critic_loss, ma.actor_loss, mb.actor_loss,
                ma.critic_grad_norm, mb.critic_grad_norm, ma.actor_grad_norm, mb.actor_grad_norm, ma.alpha, mb.alpha);
    // Q starts near 0 (output layer U(+-3e-3)): an absolute bound, 0.01 % of the reward scale.
    // Measured on this machine: relative differences of 1e-5 to 3e-4 everywhere.
    EXPECT_NEAR(ma.q_mean, mb.q_mean, 1e-4) << name;
    EXPECT_LT(rel(ma.critic_loss, mb.critic_loss), 1e-3) << name << " " << ma.critic_loss << " " << mb.critic_loss;
    EXPECT_LT(rel(ma.actor_loss, mb.actor_loss), 1e-3) << name << " " << ma.actor_loss << " " << mb.actor_loss;
    EXPECT_LT(rel(ma.critic_grad_norm, mb.critic_grad_norm), 5e-3) << name;
    EXPECT_LT(rel(ma.actor_grad_norm, mb.actor_grad_norm), 5e-3) << name;
    EXPECT_LT(rel(ma.entropy, mb.entropy), 1e-3) << name;
    // Alpha moves the same way (up: the initial policy's entropy is far below the target).
    EXPECT_GT(ma.alpha, 1.0);
    EXPECT_GT(mb.alpha, 1.0);
    EXPECT_LT(rel(ma.alpha - 1, mb.alpha - 1), 0.01) << name;
    // Checkpoints stay fp32 whatever the precision.
    for (const auto& p : b.actor()->parameters()) EXPECT_EQ(p.scalar_type(), torch::kFloat);
  }
}

// A NaN in a batch stops the update before any optimiser step: the networks keep their last
// finite values, so the last good checkpoint and weights stay good.
TEST(SacTest, ANonFiniteLossStopsTheUpdateBeforeItTouchesTheNetworks) {
  const NetFixture s(pb::REL_FNN);
  torch::manual_seed(1);
  Sac sac(Config(), s.spec);
  sac.Update(FixedBatch(s, 4, 1));
  std::vector<torch::Tensor> before;
  for (const auto& p : sac.actor()->parameters()) before.push_back(p.detach().clone());
  Batch bad = FixedBatch(s, 4, 2);
  bad.reward[3][0] = std::nan("");
  try {
    sac.Update(bad);
    FAIL() << "a NaN reward trained";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kDiverged);
    EXPECT_NE(std::string(e.what()).find("SAC update 2 diverged: critic loss = nan"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(sac.updates(), 1);
  EXPECT_EQ(sac.NonFiniteParameter(), "");
  size_t k = 0;
  for (const auto& p : sac.actor()->parameters()) EXPECT_TRUE(torch::equal(p, before[k++]));
  // A checkpoint of a network that did go non-finite is refused, naming the parameter.
  {
    torch::NoGradGuard g;
    sac.actor()->parameters()[1][0] = INFINITY;
  }
  EXPECT_NE(sac.NonFiniteParameter().find("actor."), std::string::npos) << sac.NonFiniteParameter();
  const std::string path = ::testing::TempDir() + "/diverged.ckpt";
  std::remove(path.c_str());
  CheckpointMeta meta;
  try {
    SaveCheckpoint(path, meta, sac);
    FAIL() << "a non-finite checkpoint was written";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kDiverged);
  }
  EXPECT_FALSE(std::ifstream(path).good());
  EXPECT_THROW(nets::ExportActorWeights(sac.actor()), Error);
}

TEST(WeightsTest, NonFiniteWeightsAreRefusedAndTheActorKeepsItsOwn) {
  const NetFixture s(pb::REL_FNN);
  torch::manual_seed(4);
  nets::Actor a(s.spec), b(s.spec);
  std::vector<torch::Tensor> before;
  for (const auto& p : b->parameters()) before.push_back(p.detach().clone());
  {
    torch::NoGradGuard g;
    a->parameters()[0][0][0] = std::nan("");
  }
  // Built by hand: the export itself refuses a non-finite actor.
  std::ostringstream os;
  torch::serialize::OutputArchive archive;
  a->save(archive);
  archive.save_to(os);
  const std::string blob = PackSections("SKYSEPWT", 1, {{"spec", nets::DescribeSpec(a->spec())},
                                                        {"version", "9"},
                                                        {"actor", os.str()}});
  try {
    nets::ImportActorWeights(blob, &b);
    FAIL() << "NaN weights were loaded";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("is not finite"), std::string::npos) << e.what();
  }
  size_t k = 0;
  for (const auto& p : b->parameters()) EXPECT_TRUE(torch::equal(p, before[k++]));
}

TEST(WeightsTest, ExportImportRoundTripsAndRefusesMismatches) {
  const NetFixture s(pb::REL_TRANSFORMER);
  torch::manual_seed(4);
  nets::Actor a(s.spec), b(s.spec);
  const std::string blob = nets::ExportActorWeights(a);
  nets::ImportActorWeights(blob, &b);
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
