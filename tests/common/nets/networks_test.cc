#include "common/nets/networks.h"

#include <ATen/autocast_mode.h>

#include <cmath>
#include <map>

#include <cstdio>

#include <gtest/gtest.h>

#include "common/nets/precision.h"
#include "common/nets/token_attention.h"
#include "tests/common/nets/nets_test_util.h"
#include "tests/common/sim/sim_test_util.h"

namespace skysep::nets {
namespace {

using testing::NetFixture;

std::map<std::string, std::vector<int64_t>> Shapes(const torch::nn::Module& m) {
  std::map<std::string, std::vector<int64_t>> out;
  for (const auto& p : m.named_parameters()) out[p.key()] = p.value().sizes().vec();
  return out;
}

TEST(NetworksTest, NamedParametersOfEachActor) {
  using S = std::map<std::string, std::vector<int64_t>>;
  const S mlp18 = {{"fc1.weight", {256, 18}},    {"fc1.bias", {256}},
                   {"fc2.weight", {256, 256}},   {"fc2.bias", {256}},
                   {"mu.weight", {2, 256}},      {"mu.bias", {2}},
                   {"log_std.weight", {2, 256}}, {"log_std.bias", {2}}};
  S abs_fnn = mlp18;
  abs_fnn["fc1.weight"] = {256, 19};
  EXPECT_EQ(Shapes(*Actor(NetFixture(pb::ABS_FNN).spec)), abs_fnn);
  EXPECT_EQ(Shapes(*Actor(NetFixture(pb::REL_FNN).spec)), mlp18);
  S abs_tr = abs_fnn;
  abs_tr["encoder.w_q.weight"] = {12, 7};
  abs_tr["encoder.w_k.weight"] = {12, 4};
  abs_tr["encoder.w_v.weight"] = {12, 4};
  EXPECT_EQ(Shapes(*Actor(NetFixture(pb::ABS_TRANSFORMER).spec)), abs_tr);
  S rel_tr = mlp18;
  rel_tr["encoder.w_q.weight"] = {15, 3};
  rel_tr["encoder.w_k.weight"] = {15, 5};
  rel_tr["encoder.w_v.weight"] = {15, 5};
  EXPECT_EQ(Shapes(*Actor(NetFixture(pb::REL_TRANSFORMER).spec)), rel_tr);
}

TEST(NetworksTest, CriticsTakeTheActionInQueryAndMlp) {
  const auto shapes = Shapes(*Critic(NetFixture(pb::REL_TRANSFORMER).spec));
  EXPECT_EQ(shapes.at("encoder.w_q.weight"), (std::vector<int64_t>{15, 5}));
  EXPECT_EQ(shapes.at("fc1.weight"), (std::vector<int64_t>{256, 20}));
  EXPECT_EQ(shapes.at("out.weight"), (std::vector<int64_t>{1, 256}));
  EXPECT_EQ(Shapes(*Critic(NetFixture(pb::REL_FNN).spec)).at("fc1.weight"),
            (std::vector<int64_t>{256, 20}));
  // Buffers (normalisation) are registered and therefore saved.
  Critic c(NetFixture(pb::ABS_TRANSFORMER).spec);
  EXPECT_EQ(c->named_buffers().size(), 2u);
}

TEST(NetworksTest, ParameterBytesWithinThreePercentOfTableV) {
  // Table V, kB = 1000 bytes: evaluation (actor) and training (actor + two critics + their
  // two targets) sizes.
  const struct {
    pb::Architecture a;
    double eval_kb, train_kb;
  } table[] = {{pb::ABS_FNN, 289, 1436},
               {pb::REL_FNN, 289, 1436},
               {pb::ABS_TRANSFORMER, 291, 1447},
               {pb::REL_TRANSFORMER, 296, 1471}};
  for (const auto& row : table) {
    for (const auto networks : {pb::LearnerConfig::CLEAN, pb::LearnerConfig::ATCENV}) {
      const NetSpec spec = NetFixture(row.a, 20, pb::PAPER, networks).spec;
      const double actor = ParameterBytes(*Actor(spec)) / 1000.0;
      const double train = actor + 4 * ParameterBytes(*Critic(spec)) / 1000.0;
      EXPECT_NEAR(actor / row.eval_kb, 1.0, 0.03) << ArchitectureName(row.a) << " " << actor;
      EXPECT_NEAR(train / row.train_kb, 1.0, 0.03) << ArchitectureName(row.a) << " " << train;
      // The published code's training set (learner.algorithm = sac_value): actor, Q1, Q2, V and
      // V-bar, what Table V counts.
      const double value_train =
          actor + (2 * ParameterBytes(*Critic(spec)) + 2 * ParameterBytes(*Value(spec))) / 1000.0;
      EXPECT_NEAR(value_train / row.train_kb, 1.0, 0.03)
          << ArchitectureName(row.a) << " " << value_train;
      std::printf(
          "%s, %s networks: actor %.1f kB, twin-Q set %.1f kB, value set %.1f kB (Table V %.0f / "
          "%.0f)\n",
          ArchitectureName(row.a), NetworksName(networks), actor, train, value_train, row.eval_kb,
          row.train_kb);
    }
  }
}

// Deterministic actor outputs and critic values for every aircraft of one scene.
std::pair<torch::Tensor, torch::Tensor> Outputs(const NetFixture& s, Actor& actor, Critic& critic,
                                                const sim::Scene& scene) {
  torch::NoGradGuard g;
  const NetInput in = s.featurizer->AllAircraft(std::span<const sim::Scene>(&scene, 1));
  const auto a = actor->forward(in, true).action;
  return {a, critic->forward(in, a)};
}

// Each transformer in each network set (learner.networks), on the atcenv profile's statistics
// for the atcenv set.
using TransformerParam = std::pair<pb::Architecture, pb::LearnerConfig::Networks>;
class TransformerTest : public ::testing::TestWithParam<TransformerParam> {
 protected:
  pb::Architecture arch() const { return GetParam().first; }
  bool atcenv() const { return GetParam().second == pb::LearnerConfig::ATCENV; }
  NetFixture Fixture(int n = 20) const {
    return NetFixture(arch(), n, atcenv() ? pb::ATCENV : pb::PAPER, GetParam().second);
  }
};

TEST_P(TransformerTest, ShufflingOtherAircraftChangesNothing) {
  const NetFixture s = Fixture();
  torch::manual_seed(3);
  Actor actor(s.spec);
  Critic critic(s.spec);
  const sim::Scene scene = s.Scene(4);
  std::vector<int> perm(20);
  for (int i = 0; i < 20; ++i) perm[i] = (7 * i + 3) % 20;
  sim::Scene shuffled = scene;
  for (int i = 0; i < 20; ++i) {
    for (auto [dst, src] : {std::pair{&shuffled.x, &scene.x},
                            {&shuffled.y, &scene.y},
                            {&shuffled.track, &scene.track},
                            {&shuffled.speed, &scene.speed},
                            {&shuffled.target_x, &scene.target_x},
                            {&shuffled.target_y, &scene.target_y}}) {
      (*dst)[i] = (*src)[perm[i]];
    }
  }
  const auto [a, q] = Outputs(s, actor, critic, scene);
  const auto [a2, q2] = Outputs(s, actor, critic, shuffled);
  const auto idx = torch::tensor(std::vector<int64_t>(perm.begin(), perm.end()));
  EXPECT_TRUE(torch::allclose(a2, a.index_select(0, idx), 0, 1e-5));
  EXPECT_TRUE(torch::allclose(q2, q.index_select(0, idx), 0, 1e-5));
}

TEST_P(TransformerTest, RotatingTheSceneLeavesOnlyTheRelativeTransformerUnchanged) {
  const NetFixture s = Fixture();
  torch::manual_seed(5);
  Actor actor(s.spec);
  Critic critic(s.spec);
  // Larger weights than the init so that differences show.
  {
    torch::NoGradGuard g;
    for (auto& p : actor->parameters()) p.normal_(0, 0.5);
  }
  const sim::Scene scene = s.Scene(6);
  const sim::Scene moved = sim::testing::RotateTranslate(scene, 130.0, 20000.0, -35000.0);
  const auto [a, q] = Outputs(s, actor, critic, scene);
  const auto [a2, q2] = Outputs(s, actor, critic, moved);
  const double diff = (a - a2).abs().max().item<double>();
  // Only the clean relative transformer is invariant: the atcenv one rotates by the key's
  // track with the wrong sign and reads the absolute position in its query (spec item 9).
  if (arch() == pb::REL_TRANSFORMER && !atcenv()) {
    EXPECT_LT(diff, 1e-4);
    EXPECT_TRUE(torch::allclose(q, q2, 1e-4, 1e-5));
  } else {
    EXPECT_GT(diff, 1e-2);
  }
}

TEST_P(TransformerTest, SameNetworkRunsAtTenTwentyAndFortyAircraft) {
  const NetFixture trained = Fixture(20);
  Actor actor(trained.spec);
  for (int n : {10, 20, 40}) {
    const NetFixture s = Fixture(n);
    const sim::Scene scene = s.Scene(8);
    torch::NoGradGuard g;
    const auto out =
        actor->forward(s.featurizer->AllAircraft(std::span<const sim::Scene>(&scene, 1)), true);
    EXPECT_EQ(out.action.size(0), n);
    EXPECT_TRUE(torch::isfinite(out.action).all().item<bool>());
  }
}

TEST_P(TransformerTest, PaddingMasksMissingAircraft) {
  const NetFixture s10 = Fixture(10);
  const NetFixture s20 = Fixture(20);
  torch::manual_seed(9);
  Actor actor(s20.spec);
  const std::vector<sim::Scene> mixed = {s10.Scene(1), s20.Scene(2)};
  torch::NoGradGuard g;
  const auto together = actor->forward(s20.featurizer->AllAircraft(mixed), true).action;
  const auto alone =
      actor->forward(s10.featurizer->AllAircraft(std::span(mixed).subspan(0, 1)), true).action;
  ASSERT_EQ(together.size(0), 30);
  EXPECT_TRUE(torch::allclose(together.slice(0, 0, 10), alone, 0, 1e-6));
}

INSTANTIATE_TEST_SUITE_P(
    Both, TransformerTest,
    ::testing::Values(TransformerParam{pb::ABS_TRANSFORMER, pb::LearnerConfig::CLEAN},
                      TransformerParam{pb::REL_TRANSFORMER, pb::LearnerConfig::CLEAN},
                      TransformerParam{pb::ABS_TRANSFORMER, pb::LearnerConfig::ATCENV},
                      TransformerParam{pb::REL_TRANSFORMER, pb::LearnerConfig::ATCENV}),
    [](const auto& info) {
      return std::string(info.param.first == pb::ABS_TRANSFORMER ? "Absolute" : "Relative") +
             (info.param.second == pb::LearnerConfig::ATCENV ? "Atcenv" : "");
    });

TEST(NetworksTest, OneAircraftRowsEqualTheirRowsInAllAircraft) {
  for (pb::Architecture a : {pb::REL_FNN, pb::REL_TRANSFORMER}) {
    const NetFixture s(a);
    Actor actor(s.spec);
    const std::vector<sim::Scene> scenes = {s.Scene(1), s.Scene(2)};
    torch::NoGradGuard g;
    const auto all = actor->forward(s.featurizer->AllAircraft(scenes), true).action;
    const std::vector<int> agents = {3, 17};
    const auto rows = actor->forward(s.featurizer->OneAircraft(scenes, agents), true).action;
    EXPECT_TRUE(torch::allclose(rows[0], all[3], 0, 1e-6));
    EXPECT_TRUE(torch::allclose(rows[1], all[20 + 17], 0, 1e-6));
  }
}

TEST(AttentionTest, EqualsProjectingEveryKeyWithTheSameGradients) {
  torch::manual_seed(3);
  const int64_t r = 7, m = 4, d = 5, e = 5, qdim = 5;
  const auto qin = torch::randn({r, qdim}, torch::requires_grad());
  const auto w_q = torch::randn({kHeads * d, qdim}, torch::requires_grad());
  const auto w_k = torch::randn({kHeads * d, e}, torch::requires_grad());
  const auto w_v = torch::randn({kHeads * d, e}, torch::requires_grad());
  AttentionInputs in;
  in.keys = torch::randn({r, m, e});
  in.valid = torch::rand({r, m}) > 0.3;
  in.valid[0] = torch::zeros({m}, torch::kBool);  // no valid key: attends to nothing
  in.valid[1] = torch::ones({m}, torch::kBool);
  in.valid[2] = torch::tensor({false, true, false, false});
  // The textbook form: project the query, every key and value, then attend.
  const auto q = torch::matmul(qin, w_q.t()).view({r, kHeads, d});
  const auto k = torch::matmul(in.keys, w_k.t()).view({r, m, kHeads, d});
  const auto v = torch::matmul(in.keys, w_v.t()).view({r, m, kHeads, d});
  auto scores = torch::einsum("rhd,rmhd->rhm", {q, k}) / std::sqrt(static_cast<double>(d));
  const auto valid_h = in.valid.unsqueeze(1);
  scores = scores.masked_fill(valid_h.logical_not(), -1e30);
  const auto w = torch::softmax(scores, -1) * valid_h.to(torch::kFloat);
  const auto expected = torch::einsum("rhm,rmhd->rhd", {w, v}).reshape({r, -1});
  const auto got = Attention(qin, w_q, w_k, w_v, in);
  ASSERT_EQ(got.sizes(), expected.sizes());
  EXPECT_TRUE(torch::allclose(got, expected, 1e-4, 1e-4)) << (got - expected).abs().max();
  EXPECT_EQ(got[0].abs().max().item<float>(), 0.f);
  // Gradients of a weighted sum, through both forms, for every input that has one.
  const auto probe = torch::randn({r, kHeads * d});
  const std::vector<torch::Tensor> inputs = {qin, w_q, w_k, w_v};
  const auto ge = torch::autograd::grad({(expected * probe).sum()}, inputs);
  const auto gg = torch::autograd::grad({(got * probe).sum()}, inputs);
  for (size_t i = 0; i < inputs.size(); ++i) {
    EXPECT_TRUE(torch::allclose(gg[i], ge[i], 1e-3, 1e-3))
        << "input " << i << ": " << (gg[i] - ge[i]).abs().max();
  }
}

TEST(Fp32HeadTest, MatchesAnFp32LinearOfTheBf16InputWithItsGradients) {
  torch::manual_seed(4);
  const int64_t r = 1500, n = 256, o = 4;  // more rows than one parallel chunk
  const auto h = torch::randn({r, n}).to(torch::kBFloat16).requires_grad_(true);
  const auto w = (torch::randn({o, n}) * 0.1).requires_grad_(true);
  const auto b = torch::randn({o}, torch::requires_grad());
  const auto got = Fp32HeadOfBf16(h, w, b);
  ASSERT_EQ(got.scalar_type(), torch::kFloat);
  const auto h32 = h.detach().to(torch::kFloat).requires_grad_(true);
  const auto expected = torch::nn::functional::linear(h32, w, b);
  EXPECT_TRUE(torch::allclose(got, expected, 1e-5, 1e-5)) << (got - expected).abs().max();
  const auto probe = torch::randn({r, o});
  const auto gg = torch::autograd::grad({(got * probe).sum()}, {h, w, b});
  const auto ge = torch::autograd::grad({(expected * probe).sum()}, {h32, w, b});
  EXPECT_EQ(gg[0].scalar_type(), torch::kBFloat16);
  // h's gradient is the fp32 one rounded to bf16 (8 significant bits).
  EXPECT_TRUE(torch::allclose(gg[0].to(torch::kFloat), ge[0], 8e-3, 1e-6))
      << (gg[0].to(torch::kFloat) - ge[0]).abs().max();
  EXPECT_TRUE(torch::allclose(gg[1], ge[1], 1e-4, 1e-3)) << (gg[1] - ge[1]).abs().max();
  EXPECT_TRUE(torch::allclose(gg[2], ge[2], 1e-4, 1e-3)) << (gg[2] - ge[2]).abs().max();
}

TEST(FusedKernelsTest, PropagateNaN) {
  auto h = torch::ones({3, 16}).to(torch::kBFloat16);
  h[1][5] = std::nanf("");
  const auto w = torch::ones({2, 16}, torch::requires_grad());
  const auto out = Fp32HeadOfBf16(h, w, torch::zeros({2}));
  EXPECT_FALSE(torch::isnan(out[0]).any().item<bool>());
  EXPECT_TRUE(torch::isnan(out[1]).all().item<bool>());
  AttentionInputs in;
  in.keys = torch::randn({2, 3, 5});
  in.valid = torch::ones({2, 3}, torch::kBool);
  auto qin = torch::randn({2, 5});
  qin[1][0] = std::nanf("");
  const auto att =
      Attention(qin, torch::randn({15, 5}), torch::randn({15, 5}), torch::randn({15, 5}), in);
  EXPECT_FALSE(torch::isnan(att[0]).any().item<bool>());
  EXPECT_TRUE(torch::isnan(att[1]).all().item<bool>());
}

TEST(NetworksTest, PreparedInputsGiveTheSameOutputs) {
  for (pb::Architecture a : {pb::ABS_TRANSFORMER, pb::REL_TRANSFORMER}) {
    const NetFixture s(a);
    Actor actor(s.spec);
    Critic critic(s.spec);
    torch::NoGradGuard g;
    const NetInput in = s.featurizer->AllAircraft(std::vector<sim::Scene>{s.Scene(1), s.Scene(2)});
    const NetInput prepared = actor->Prepare(in);
    ASSERT_TRUE(prepared.prepared);
    const auto act = torch::rand({in.rows(), 2}) * 2 - 1;
    EXPECT_TRUE(
        torch::equal(actor->forward(in, true).action, actor->forward(prepared, true).action));
    EXPECT_TRUE(torch::equal(critic->forward(in, act), critic->forward(prepared, act)));
  }
}

TEST(PrecisionTest, AutoPicksBf16OnlyWithNativeSupportAndOneDnn) {
  const Bf16Support both{"avx512_bf16", true}, no_cpu{"", true}, no_lib{"amx_bf16", false};
  EXPECT_TRUE(ResolvePrecision(pb::AUTO, both).bf16);
  EXPECT_NE(ResolvePrecision(pb::AUTO, both).reason.find("avx512_bf16"), std::string::npos);
  const PrecisionChoice c = ResolvePrecision(pb::AUTO, no_cpu);
  EXPECT_FALSE(c.bf16);
  EXPECT_NE(c.reason.find("no native bf16"), std::string::npos) << c.reason;
  EXPECT_FALSE(ResolvePrecision(pb::AUTO, no_lib).bf16);
  EXPECT_FALSE(ResolvePrecision(pb::FP32, both).bf16);
  const PrecisionChoice forced = ResolvePrecision(pb::BF16, no_cpu);
  EXPECT_TRUE(forced.bf16);
  EXPECT_NE(forced.reason.find("emulated"), std::string::npos) << forced.reason;
  EXPECT_STREQ(forced.name(), "bf16");
}

TEST(PrecisionTest, Bf16ScopeKeepsOutputsFp32AndCloseAndRestoresState) {
  for (pb::Architecture a : {pb::REL_FNN, pb::REL_TRANSFORMER}) {
    const NetFixture s(a);
    torch::manual_seed(5);
    Actor actor(s.spec);
    Critic critic(s.spec);
    torch::NoGradGuard g;
    const NetInput in = s.featurizer->AllAircraft(std::vector<sim::Scene>{s.Scene(1), s.Scene(2)});
    const auto act = torch::rand({in.rows(), 2}) * 2 - 1;
    const auto q32 = critic->forward(in, act);
    const auto mean32 = actor->forward(in, true).mean;
    torch::Tensor q16, mean16;
    {
      LowPrecisionScope lp(true);
      EXPECT_TRUE(at::autocast::is_cpu_enabled());
      q16 = critic->forward(in, act);
      mean16 = actor->forward(in, true).mean;
    }
    EXPECT_FALSE(at::autocast::is_cpu_enabled());
    // The output layers are fp32 islands; the hidden layers ran in bf16 (not bit-equal).
    EXPECT_EQ(q16.scalar_type(), torch::kFloat) << ArchitectureName(a);
    EXPECT_EQ(mean16.scalar_type(), torch::kFloat);
    EXPECT_FALSE(torch::equal(q16, q32)) << ArchitectureName(a);
    const double q_scale = q32.abs().max().item<double>();
    EXPECT_LT((q16 - q32).abs().max().item<double>(), 0.02 * q_scale) << ArchitectureName(a);
    EXPECT_LT((mean16 - mean32).abs().max().item<double>(),
              0.02 * mean32.abs().max().item<double>() + 1e-6);
  }
}

TEST(TanhGaussianTest, LogProbIsANormalisedDensityMatchingSamples) {
  const double mu = 0.4, log_std = -0.3;
  // Integrate the one-dimensional density over a fine grid of a in (-1, 1).
  const int64_t n = 400000;
  const auto a = -1 + (torch::arange(n, torch::kFloat64) + 0.5) * (2.0 / n);
  const auto z = torch::atanh(a).view({n, 1});
  const auto density =
      torch::exp(TanhGaussianLogProb(z, torch::full({n, 1}, mu, torch::kFloat64),
                                     torch::full({n, 1}, log_std, torch::kFloat64)))
          .view({n}) *
      (2.0 / n);
  const double integral = density.sum().item<double>();
  const double bin_mass =
      (density * ((a > 0.2) & (a < 0.5)).to(torch::kFloat64)).sum().item<double>();
  EXPECT_NEAR(integral, 1.0, 2e-3);
  torch::manual_seed(1);
  const auto samples =
      torch::tanh(mu + std::exp(log_std) * torch::randn({400000}, torch::kFloat64));
  const double frac = ((samples > 0.2) & (samples < 0.5)).to(torch::kFloat64).mean().item<double>();
  EXPECT_NEAR(frac, bin_mass, 3e-3);
}

}  // namespace
}  // namespace skysep::nets
