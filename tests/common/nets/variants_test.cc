// The attention variants of the paper's discussion and the rel-gru baseline (networks.h):
// additive attention and the GRU against hand-computed formulas, k-nearest keys, permutation
// invariance, sizes against Table V.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "common/nets/networks.h"
#include "tests/common/nets/nets_test_util.h"

namespace skysep::nets {
namespace {

using testing::NetFixture;

NetFixture Fixture(pb::Architecture a, int n,
                   pb::LearnerConfig::Attention attention = pb::LearnerConfig::DOT, int64_t k = 0,
                   pb::LearnerConfig::Networks networks = pb::LearnerConfig::CLEAN) {
  NetFixture f(a, n, networks == pb::LearnerConfig::ATCENV ? pb::ATCENV : pb::PAPER, networks);
  f.spec.attention = attention;
  f.spec.attention_k = k;
  return f;
}

NetInput Input(const NetFixture& f, const sim::Scene& scene) {
  return f.featurizer->AllAircraft(std::span<const sim::Scene>(&scene, 1));
}

torch::Tensor Param(const torch::nn::Module& m, const std::string& name) {
  return m.named_parameters()[name].detach().to(torch::kDouble);
}

// Spreads the encoder's weights (N(0, sd)) and the actor's heads (N(0, 0.05)) so that
// differences between variants show in the actions without saturating their tanh.
void Spread(torch::nn::Module& m, double sd, uint64_t seed) {
  torch::manual_seed(seed);
  torch::NoGradGuard g;
  for (auto& p : m.named_parameters()) {
    if (p.key().rfind("encoder.", 0) == 0) p.value().normal_(0, sd);
    if (p.key().rfind("mu.", 0) == 0 || p.key().rfind("log_std.", 0) == 0)
      p.value().normal_(0, 0.05);
  }
}

// The actor's deterministic action from its encoder's output features (R, F), in double.
torch::Tensor ActorHead(const Actor& actor, const torch::Tensor& features) {
  const auto lin = [&](const torch::Tensor& x, const std::string& l) {
    return torch::matmul(x, Param(*actor, l + ".weight").t()) + Param(*actor, l + ".bias");
  };
  auto h = torch::relu(lin(features, "fc1"));
  h = torch::relu(lin(h, "fc2"));
  return torch::tanh(torch::tanh(lin(h, "mu")));
}

// Pair tokens (R, N, 5) and which are keys, in aircraft order: the dot relative transformer's
// prepared inputs (tested against the geometry in networks_test and atcenv_networks_test).
std::pair<torch::Tensor, torch::Tensor> PairTokens(const sim::Scene& scene) {
  const NetFixture f(pb::REL_TRANSFORMER, scene.num_aircraft());
  Actor plain(f.spec);
  const auto prepared = plain->Prepare(Input(f, scene)).prepared;
  return {prepared->keys.to(torch::kDouble), prepared->valid};
}

TEST(AdditiveAttentionTest, ActorEqualsTheFormulaOnAThreeAircraftScene) {
  const NetFixture f = Fixture(pb::REL_TRANSFORMER, 3, pb::LearnerConfig::ADDITIVE);
  Actor actor(f.spec);
  Spread(*actor, 0.5, 11);
  const sim::Scene scene = f.Scene(5);
  const NetInput in = Input(f, scene);
  const auto prepared = actor->Prepare(in).prepared;
  const auto query = prepared->query.to(torch::kDouble);  // (3, 3)
  const auto [keys, valid] = PairTokens(scene);
  const auto wq = Param(*actor, "encoder.w_q.weight"), wk = Param(*actor, "encoder.w_k.weight");
  const auto wv = Param(*actor, "encoder.w_v.weight"), v = Param(*actor, "encoder.v");
  const int64_t d = 5;
  std::vector<torch::Tensor> rows;
  for (int64_t i = 0; i < 3; ++i) {
    std::vector<torch::Tensor> heads;
    for (int64_t h = 0; h < kHeads; ++h) {
      const auto wqh = wq.slice(0, h * d, (h + 1) * d), wkh = wk.slice(0, h * d, (h + 1) * d);
      const auto wvh = wv.slice(0, h * d, (h + 1) * d);
      std::vector<double> score;
      std::vector<int64_t> who;
      for (int64_t j = 0; j < 3; ++j) {
        if (j == i) continue;
        const auto z = torch::tanh(torch::mv(wqh, query[i]) + torch::mv(wkh, keys[i][j]));
        score.push_back(torch::dot(v[h], z).item<double>());
        who.push_back(j);
      }
      const double mx = *std::max_element(score.begin(), score.end());
      double sum = 0;
      for (double& s : score) sum += (s = std::exp(s - mx));
      auto out = torch::zeros({d}, torch::kDouble);
      for (size_t m = 0; m < who.size(); ++m)
        out += score[m] / sum * torch::mv(wvh, keys[i][who[m]]);
      heads.push_back(out);
    }
    heads.push_back(query[i]);
    rows.push_back(torch::cat(heads));
  }
  torch::NoGradGuard g;
  const auto expected = ActorHead(actor, torch::stack(rows));
  const auto got = actor->forward(in, true).action.to(torch::kDouble);
  EXPECT_TRUE(torch::allclose(got, expected, 1e-5, 1e-6)) << got << expected;
  // And it is not the dot product's output with the same projections.
  Actor dot(Fixture(pb::REL_TRANSFORMER, 3).spec);
  {
    torch::NoGradGuard ng;
    for (const auto& p : dot->named_parameters())
      p.value().copy_(actor->named_parameters()[p.key()]);
  }
  EXPECT_GT((dot->forward(in, true).action - got.to(torch::kFloat)).abs().max().item<double>(),
            1e-3);
}

TEST(AdditiveAttentionTest, GradientsMatchTheUnfusedFormAndEmptyRowsGiveZero) {
  torch::manual_seed(3);
  const int64_t r = 6, m = 4, d = 5, e = 5, qdim = 5;
  const auto qin = torch::randn({r, qdim}, torch::requires_grad());
  const auto w_q = torch::randn({kHeads * d, qdim}, torch::requires_grad());
  const auto w_k = torch::randn({kHeads * d, e}, torch::requires_grad());
  const auto w_v = torch::randn({kHeads * d, e}, torch::requires_grad());
  const auto v = torch::randn({kHeads, d}, torch::requires_grad());
  AttentionInputs in;
  in.keys = torch::randn({r, m, e});
  in.valid = torch::rand({r, m}) > 0.3;
  in.valid[0] = torch::zeros({m}, torch::kBool);
  in.valid[1] = torch::ones({m}, torch::kBool);
  const auto q = torch::matmul(qin, w_q.t()).view({r, 1, kHeads, d});
  const auto k = torch::matmul(in.keys, w_k.t()).view({r, m, kHeads, d});
  const auto vals = torch::matmul(in.keys, w_v.t()).view({r, m, kHeads, d});
  auto score = (torch::tanh(q + k) * v).sum(-1);  // (r, m, h)
  const auto vh = in.valid.unsqueeze(2);
  const auto w =
      torch::softmax(score.masked_fill(vh.logical_not(), -1e30), 1) * vh.to(torch::kFloat);
  const auto expected = torch::einsum("rmh,rmhd->rhd", {w, vals}).reshape({r, -1});
  const auto got = AdditiveAttention(qin, w_q, w_k, w_v, v, in);
  EXPECT_TRUE(torch::allclose(got, expected, 1e-5, 1e-5)) << (got - expected).abs().max();
  EXPECT_EQ(got[0].abs().max().item<float>(), 0.f);
  const auto probe = torch::randn({r, kHeads * d});
  const std::vector<torch::Tensor> inputs = {qin, w_q, w_k, w_v, v};
  const auto ge = torch::autograd::grad({(expected * probe).sum()}, inputs);
  const auto gg = torch::autograd::grad({(got * probe).sum()}, inputs);
  for (size_t i = 0; i < inputs.size(); ++i) {
    EXPECT_TRUE(torch::isfinite(gg[i]).all().item<bool>()) << "input " << i;
    EXPECT_TRUE(torch::allclose(gg[i], ge[i], 1e-4, 1e-4)) << "input " << i;
  }
}

TEST(AttentionTest, OverTheFusedKernelsKeyLimitTheUnfusedFormAgrees) {
  // 300 keys: past kTokenAttentionMaxKeys, so Attention runs unfused; the first 200 keys alone
  // run fused, and with the other 100 masked both give the same.
  torch::manual_seed(8);
  const int64_t r = 5, m = 300, e = 5;
  const auto qin = torch::randn({r, 3});
  const auto w_q = torch::randn({15, 3}), w_k = torch::randn({15, e}), w_v = torch::randn({15, e});
  AttentionInputs wide, narrow;
  wide.keys = torch::randn({r, m, e});
  wide.valid = torch::rand({r, m}) > 0.2;
  wide.valid.slice(1, 200).fill_(false);
  narrow.keys = wide.keys.slice(1, 0, 200).contiguous();
  narrow.valid = wide.valid.slice(1, 0, 200).contiguous();
  const auto a = Attention(qin, w_q, w_k, w_v, wide), b = Attention(qin, w_q, w_k, w_v, narrow);
  EXPECT_TRUE(torch::allclose(a, b, 1e-4, 1e-5)) << (a - b).abs().max();
}

TEST(GruTest, ActorEqualsTheRecurrenceOverTheOthersFarthestFirst) {
  const NetFixture f = Fixture(pb::REL_GRU, 3);
  Actor actor(f.spec);
  Spread(*actor, 0.5, 12);
  const sim::Scene scene = f.Scene(7);
  const NetInput in = Input(f, scene);
  const auto query = actor->Prepare(in).prepared->query.to(torch::kDouble);
  const auto [keys, valid] = PairTokens(scene);
  const auto w_ih = Param(*actor, "encoder.gru.weight_ih"),
             w_hh = Param(*actor, "encoder.gru.weight_hh");
  const auto b_ih = Param(*actor, "encoder.gru.bias_ih"),
             b_hh = Param(*actor, "encoder.gru.bias_hh");
  const int64_t hs = kGruHidden;
  std::vector<torch::Tensor> rows;
  for (int64_t i = 0; i < 3; ++i) {
    std::vector<std::pair<double, int64_t>> others;  // (distance, aircraft)
    for (int64_t j = 0; j < 3; ++j) {
      if (j == i) continue;
      const double fwd = keys[i][j][0].item<double>(), left = keys[i][j][1].item<double>();
      others.push_back({std::hypot(fwd, left), j});
    }
    std::sort(others.rbegin(), others.rend());  // farthest first, nearest last
    auto h = torch::zeros({hs}, torch::kDouble);
    for (const auto& [dist, j] : others) {
      const auto gi = torch::mv(w_ih, keys[i][j]) + b_ih, gh = torch::mv(w_hh, h) + b_hh;
      const auto r = torch::sigmoid(gi.slice(0, 0, hs) + gh.slice(0, 0, hs));
      const auto z = torch::sigmoid(gi.slice(0, hs, 2 * hs) + gh.slice(0, hs, 2 * hs));
      const auto n = torch::tanh(gi.slice(0, 2 * hs) + r * gh.slice(0, 2 * hs));
      h = (1 - z) * n + z * h;
    }
    rows.push_back(torch::cat({h, query[i]}));
  }
  torch::NoGradGuard g;
  const auto got = actor->forward(in, true).action.to(torch::kDouble);
  EXPECT_TRUE(torch::allclose(got, ActorHead(actor, torch::stack(rows)), 1e-5, 1e-6));
}

// Some of a scene's aircraft in some order (aircraft i of the result is perm[i] of `s`).
sim::Scene Permuted(const sim::Scene& s, const std::vector<int>& perm) {
  sim::Scene out = s;
  out.Resize(static_cast<int>(perm.size()));
  for (int i = 0; i < out.num_aircraft(); ++i) {
    for (auto [dst, src] : {std::pair{&out.x, &s.x},
                            {&out.y, &s.y},
                            {&out.track, &s.track},
                            {&out.speed, &s.speed},
                            {&out.target_x, &s.target_x},
                            {&out.target_y, &s.target_y}}) {
      (*dst)[i] = (*src)[perm[static_cast<size_t>(i)]];
    }
  }
  return out;
}

struct Variant {
  pb::Architecture architecture;
  pb::LearnerConfig::Attention attention;
  int64_t k;
  pb::LearnerConfig::Networks networks = pb::LearnerConfig::CLEAN;
};

class VariantTest : public ::testing::TestWithParam<Variant> {
 protected:
  NetFixture Make(int n) const {
    return Fixture(GetParam().architecture, n, GetParam().attention, GetParam().k,
                   GetParam().networks);
  }
};

TEST_P(VariantTest, ShufflingTheAircraftOnlyShufflesTheOutputs) {
  const NetFixture f = Make(20);
  Actor actor(f.spec);
  Critic critic(f.spec);
  Spread(*actor, 0.3, 4);
  const sim::Scene scene = f.Scene(4);
  std::vector<int> perm(20);
  for (int i = 0; i < 20; ++i) perm[static_cast<size_t>(i)] = (7 * i + 3) % 20;
  torch::NoGradGuard g;
  const auto in = Input(f, scene), in2 = Input(f, Permuted(scene, perm));
  const auto a = actor->forward(in, true).action, a2 = actor->forward(in2, true).action;
  const auto idx = torch::tensor(std::vector<int64_t>(perm.begin(), perm.end()));
  EXPECT_TRUE(torch::allclose(a2, a.index_select(0, idx), 0, 1e-5));
  EXPECT_TRUE(torch::allclose(critic->forward(in2, a2), critic->forward(in, a).index_select(0, idx),
                              0, 1e-5));
}

TEST_P(VariantTest, KNearestReadsOnlyTheKNearestAndAtLeastNMinusOneIsAll) {
  const int n = 20;
  const NetFixture f = Make(n);
  NetSpec spec = f.spec;
  spec.attention_k = 0;
  Actor actor(spec);
  Spread(*actor, 0.3, 6);
  const sim::Scene scene = f.Scene(9);
  torch::NoGradGuard g;
  const auto full = actor->forward(Input(f, scene), true).action;
  const auto with_k = [&](int64_t k) {
    NetSpec sk = spec;
    sk.attention_k = k;
    Actor ak(sk);
    for (const auto& p : ak->named_parameters())
      p.value().copy_(actor->named_parameters()[p.key()]);
    return ak->forward(Input(f, scene), true).action;
  };
  for (int64_t k : {int64_t{n - 1}, int64_t{n + 5}}) {
    const auto got = with_k(k);
    EXPECT_TRUE(torch::allclose(got, full, 1e-5, 1e-6)) << k << ": " << (got - full).abs().max();
  }
  // k = 3: aircraft i's action is its action in the scene of i and its 3 nearest alone.
  const auto near3 = with_k(3);
  const NetFixture small = Make(4);
  for (int i : {0, 7, 13}) {
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      const double da = std::hypot(scene.x[a] - scene.x[i], scene.y[a] - scene.y[i]);
      const double db = std::hypot(scene.x[b] - scene.x[i], scene.y[b] - scene.y[i]);
      return da < db;
    });
    ASSERT_EQ(order[0], i);
    order.resize(4);
    const sim::Scene sub = Permuted(scene, order);
    const auto alone = actor->forward(Input(small, sub), true).action[0];
    EXPECT_TRUE(torch::allclose(near3[i], alone, 1e-5, 1e-6)) << i;
  }
  // ... which differs from reading all 19.
  EXPECT_GT((near3 - full).abs().max().item<double>(), 1e-3);
  std::printf("max |action difference| k = 3 against all: %.3g\n",
              (near3 - full).abs().max().item<double>());
}

// The k nearest keys from the simulator's pair index (Featurizer::set_nearest_keys: O(k) per
// row, the grid from 64 aircraft) are the keys the networks select from every distance: the
// same actions and Q values at N = 20 (all pairs) and N = 300 (grid), joint rows and agent rows.
TEST_P(VariantTest, TheSimulatorsNearestKeysAreTheNetworksOwn) {
  if (GetParam().k == 0) GTEST_SKIP() << "reads every aircraft";
  for (const int n : {20, 300}) {
    NetFixture f = Make(n);
    Actor actor(f.spec);
    Critic critic(f.spec);
    Spread(*actor, 0.3, 8);
    Spread(*critic, 0.3, 9);
    const sim::Scene scene = f.Scene(31 + static_cast<uint64_t>(n));
    torch::NoGradGuard g;
    const NetInput plain = Input(f, scene);
    std::vector<sim::Scene> scenes(3, scene);
    const std::vector<int> agents = {0, n / 2, n - 1};
    const NetInput plain_rows = f.featurizer->OneAircraft(scenes, agents);
    f.featurizer->set_nearest_keys(GetParam().k);
    const NetInput indexed = Input(f, scene);
    const NetInput indexed_rows = f.featurizer->OneAircraft(scenes, agents);
    ASSERT_TRUE(indexed.nearest.defined());
    ASSERT_EQ(indexed.nearest.sizes(), (std::vector<int64_t>{n, GetParam().k}));
    ASSERT_FALSE(plain.nearest.defined());
    const auto a = actor->forward(plain, true).action;
    const auto b = actor->forward(indexed, true).action;
    EXPECT_TRUE(torch::allclose(b, a, 1e-6, 1e-7)) << "n " << n << ": " << (b - a).abs().max();
    EXPECT_TRUE(torch::allclose(critic->forward(indexed, a), critic->forward(plain, a), 1e-6, 1e-6))
        << n;
    const auto ra = actor->forward(plain_rows, true).action;
    const auto rb = actor->forward(indexed_rows, true).action;
    EXPECT_TRUE(torch::allclose(rb, ra, 1e-6, 1e-7)) << "n " << n;
    EXPECT_TRUE(torch::allclose(
        ra, a.index_select(0, torch::tensor({0L, int64_t{n / 2}, int64_t{n - 1}})), 1e-5, 1e-6));
    // The networks do read them: another row's neighbours change the actions.
    NetInput wrong = indexed;
    wrong.nearest = indexed.nearest.roll(1, 0);
    EXPECT_GT((actor->forward(wrong, true).action - a).abs().max().item<double>(), 1e-3) << n;
  }
}

INSTANTIATE_TEST_SUITE_P(
    All, VariantTest,
    ::testing::Values(
        Variant{pb::REL_TRANSFORMER, pb::LearnerConfig::ADDITIVE, 0},
        Variant{pb::REL_TRANSFORMER, pb::LearnerConfig::DOT, 5},
        Variant{pb::REL_TRANSFORMER, pb::LearnerConfig::ADDITIVE, 5},
        Variant{pb::ABS_TRANSFORMER, pb::LearnerConfig::DOT, 5},
        Variant{pb::ABS_TRANSFORMER, pb::LearnerConfig::ADDITIVE, 0},
        Variant{pb::REL_GRU, pb::LearnerConfig::DOT, 0},
        Variant{pb::REL_GRU, pb::LearnerConfig::DOT, 5},
        Variant{pb::REL_TRANSFORMER, pb::LearnerConfig::DOT, 5, pb::LearnerConfig::ATCENV},
        Variant{pb::ABS_TRANSFORMER, pb::LearnerConfig::DOT, 5, pb::LearnerConfig::ATCENV}),
    [](const auto& info) {
      return std::string(ArchitectureName(info.param.architecture)).replace(3, 1, "_") +
             (info.param.attention == pb::LearnerConfig::ADDITIVE ? "_additive" : "") +
             (info.param.k > 0 ? "_k" + std::to_string(info.param.k) : "") +
             (info.param.networks == pb::LearnerConfig::ATCENV ? "_atcenv" : "");
    });

TEST(VariantSizeTest, WithinFivePercentOfTheRelativeTransformersTableVSize) {
  // Table V's relative transformer: 296 kB (actor), 1471 kB (actor, two critics and targets).
  for (const auto& [a, attention] : {std::pair{pb::REL_TRANSFORMER, pb::LearnerConfig::ADDITIVE},
                                     std::pair{pb::ABS_TRANSFORMER, pb::LearnerConfig::ADDITIVE},
                                     std::pair{pb::REL_GRU, pb::LearnerConfig::DOT}}) {
    const NetSpec spec = Fixture(a, 20, attention).spec;
    const double actor = ParameterBytes(*Actor(spec)) / 1000.0;
    const double train = actor + 4 * ParameterBytes(*Critic(spec)) / 1000.0;
    EXPECT_NEAR(actor / 296, 1.0, 0.05) << DescribeSpec(spec) << " " << actor;
    EXPECT_NEAR(train / 1471, 1.0, 0.05) << DescribeSpec(spec) << " " << train;
    std::printf("%s: actor %.1f kB, twin-Q set %.1f kB (Table V rel-transformer 296 / 1471)\n",
                DescribeSpec(spec).c_str(), actor, train);
  }
}

TEST(VariantSizeTest, AdditiveAttentionIsPartOfTheSpecButKIsNot) {
  NetSpec s = Fixture(pb::REL_TRANSFORMER, 20).spec;
  const std::string dot = DescribeSpec(s);
  s.attention_k = 16;
  EXPECT_EQ(DescribeSpec(s), dot);
  s.attention = pb::LearnerConfig::ADDITIVE;
  EXPECT_EQ(DescribeSpec(s), dot + " attention=additive");
  EXPECT_EQ(Actor(s)->named_parameters()["encoder.v"].sizes(), (std::vector<int64_t>{kHeads, 5}));
}

}  // namespace
}  // namespace skysep::nets
