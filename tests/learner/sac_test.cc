#include "learner/sac.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "common/checkpoint_file.h"
#include "common/error.h"
#include "learner/checkpoint.h"
#include "learner/learner_config.h"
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
  for (pb::Architecture arch :
       {pb::REL_FNN, pb::ABS_TRANSFORMER, pb::REL_TRANSFORMER, pb::REL_GRU}) {
    for (auto attention : {pb::LearnerConfig::DOT, pb::LearnerConfig::ADDITIVE}) {
      if (attention == pb::LearnerConfig::ADDITIVE && !nets::IsTransformer(arch)) continue;
      NetFixture s(arch);
      s.spec.attention = attention;
      torch::manual_seed(2);
      Sac sac(Config(), s.spec);
      const Batch batch = FixedBatch(s, 2, 3);
      const double first = sac.Update(batch).critic_loss;
      double last = first;
      for (int k = 0; k < 60; ++k) last = sac.Update(batch).critic_loss;
      EXPECT_LT(last, 0.5 * first) << nets::DescribeSpec(s.spec);
      EXPECT_EQ(sac.updates(), 61);
    }
  }
}

TEST(SacTest, EncoderLrScaleFollowsTheScheduleOfEpisodes) {
  pb::LearnerConfig c = Config();
  EXPECT_EQ(EncoderLrScale(c, 0), 1);
  EXPECT_EQ(EncoderLrScale(c, 1000000), 1);
  c.set_attention_lr_decay_start_episode(100);
  c.set_attention_lr_decay_end_episode(200);
  c.set_attention_lr_final_scale(0.2);
  EXPECT_EQ(EncoderLrScale(c, 50), 1);
  EXPECT_EQ(EncoderLrScale(c, 100), 1);
  EXPECT_NEAR(EncoderLrScale(c, 150), 0.6, 1e-12);
  EXPECT_NEAR(EncoderLrScale(c, 175), 0.4, 1e-12);
  EXPECT_EQ(EncoderLrScale(c, 200), 0.2);
  EXPECT_EQ(EncoderLrScale(c, 5000), 0.2);
  // Frozen after episode 300.
  c.set_attention_lr_decay_start_episode(300);
  c.set_attention_lr_decay_end_episode(300);
  c.set_attention_lr_final_scale(0);
  EXPECT_EQ(EncoderLrScale(c, 300), 1);
  EXPECT_EQ(EncoderLrScale(c, 301), 0);
}

// One update from the same state at encoder scales 1, 0.5 and 0: the critics' step is the same
// but for their encoders, whose step is scaled exactly; at 0 no encoder moves.
TEST(SacTest, EncoderLrScaleScalesOnlyTheEncodersStep) {
  for (pb::Architecture arch : {pb::REL_TRANSFORMER, pb::REL_GRU}) {
    const NetFixture s(arch);
    Batch batch = FixedBatch(s, 2, 5);
    batch.noise_next = torch::randn({batch.obs.rows(), 2});
    batch.noise_fresh = torch::randn({batch.obs.rows(), 2});
    // AllParameters() order: the actor's, q1's, q2's, then the targets' and log alpha.
    std::vector<std::string> names;
    for (const auto& p : nets::Actor(s.spec)->named_parameters())
      names.push_back("actor." + p.key());
    for (const char* net : {"q1.", "q2."}) {
      for (const auto& p : nets::Critic(s.spec)->named_parameters()) names.push_back(net + p.key());
    }
    std::vector<std::vector<torch::Tensor>> steps;  // per scale: after - before, per parameter
    for (double scale : {1.0, 0.5, 0.0}) {
      torch::manual_seed(4);
      Sac sac(Config(), s.spec, nets::PrecisionChoice{});
      std::vector<torch::Tensor> before;
      for (const auto& t : sac.AllParameters()) before.push_back(t.detach().clone());
      sac.set_encoder_lr_scale(scale);
      sac.Update(batch);
      const auto after = sac.AllParameters();
      std::vector<torch::Tensor> step;
      for (size_t k = 0; k < names.size(); ++k) step.push_back(after[k].detach() - before[k]);
      steps.push_back(step);
    }
    int encoders = 0;
    for (size_t k = 0; k < names.size(); ++k) {
      const bool encoder = names[k].find(".encoder.") != std::string::npos;
      if (encoder) {
        ++encoders;
        EXPECT_GT(steps[0][k].abs().max().item<float>(), 0.f) << names[k];
        EXPECT_EQ(steps[2][k].abs().max().item<float>(), 0.f) << names[k];
      }
      // The actor's step reads the critics just updated (scaled): compared no further.
      if (names[k].rfind("actor.", 0) == 0) continue;
      if (encoder) {
        EXPECT_TRUE(torch::allclose(steps[1][k], 0.5 * steps[0][k], 1e-4, 1e-9)) << names[k];
      } else {
        EXPECT_TRUE(torch::allclose(steps[1][k], steps[0][k], 1e-5, 1e-9)) << names[k];
        EXPECT_TRUE(torch::allclose(steps[2][k], steps[0][k], 1e-5, 1e-9)) << names[k];
      }
    }
    EXPECT_GE(encoders, 9) << nets::ArchitectureName(arch);  // actor, q1, q2: 3+ each
  }
}

// One update from the same weights, batch and noise in fp32 and in bf16.
TEST(SacTest, Bf16UpdateMatchesFp32WithinTolerances) {
  for (pb::Architecture arch :
       {pb::ABS_FNN, pb::REL_FNN, pb::ABS_TRANSFORMER, pb::REL_TRANSFORMER}) {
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
    const auto rel = [](double x, double y) {
      return std::abs(x - y) / std::max(std::abs(x), 1e-9);
    };
    const char* name = nets::ArchitectureName(arch);
    std::printf(
        "%s fp32/bf16: q %.6g/%.6g critic %.6g/%.6g actor %.6g/%.6g grad c %.6g/%.6g a %.6g/%.6g "
        "alpha %.8g/%.8g\n",
        name, ma.q_mean, mb.q_mean, ma.critic_loss, mb.critic_loss, ma.actor_loss, mb.actor_loss,
        ma.critic_grad_norm, mb.critic_grad_norm, ma.actor_grad_norm, mb.actor_grad_norm, ma.alpha,
        mb.alpha);
    // Q starts near 0 (output layer U(+-3e-3)): an absolute bound, 0.01 % of the reward scale.
    // Measured on this machine: relative differences of 1e-5 to 3e-4 everywhere.
    EXPECT_NEAR(ma.q_mean, mb.q_mean, 1e-4) << name;
    EXPECT_LT(rel(ma.critic_loss, mb.critic_loss), 1e-3)
        << name << " " << ma.critic_loss << " " << mb.critic_loss;
    EXPECT_LT(rel(ma.actor_loss, mb.actor_loss), 1e-3)
        << name << " " << ma.actor_loss << " " << mb.actor_loss;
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
  std::vector<nets::NamedTensor> tensors;
  nets::AppendModuleTensors(*a, "", &tensors);
  const std::string blob = PackSections(
      "SKYSEPWT", 2,
      {{"spec", nets::DescribeSpec(a->spec())}, {"tensors", nets::PackNamedTensors(tensors)}});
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
