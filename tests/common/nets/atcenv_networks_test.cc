// learner.networks = atcenv: each of the published code's network quirks (spec section 8, 10
// items 7-11) against the spec's formula, computed here in double precision from the raw tokens
// of a hand-built 3-aircraft scene and the encoders' own weights.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "common/nets/networks.h"
#include "tests/common/nets/nets_test_util.h"

namespace skysep::nets {
namespace {

using testing::NetFixture;
using Vec = std::vector<double>;

constexpr int kN = 3;

// Three aircraft 8-30 km apart with different tracks and speeds (targets only set the drift).
sim::Scene HandBuiltScene() {
  sim::Scene s;
  s.Resize(kN);
  const double x[] = {0.0, 8000.0, -12000.0}, y[] = {0.0, 3000.0, 27000.0};
  const double track[] = {0.3, 4.0, 2.2}, speed[] = {210.0, 245.0, 230.0};
  for (int i = 0; i < kN; ++i) {
    s.x[i] = x[i];
    s.y[i] = y[i];
    s.track[i] = track[i];
    s.speed[i] = speed[i];
    s.target_x[i] = x[i] + 1e5 * std::sin(track[i] + 0.2 * (i + 1));
    s.target_y[i] = y[i] + 1e5 * std::cos(track[i] + 0.2 * (i + 1));
  }
  return s;
}

// Row-major (out, in) weight of a bias-free projection, as doubles.
std::vector<Vec> Weight(const torch::nn::Module& m, const std::string& name) {
  const auto w = m.named_parameters()[name + ".weight"].to(torch::kDouble);
  std::vector<Vec> out(static_cast<size_t>(w.size(0)), Vec(static_cast<size_t>(w.size(1))));
  for (int64_t r = 0; r < w.size(0); ++r) {
    for (int64_t c = 0; c < w.size(1); ++c) out[r][c] = w[r][c].item<double>();
  }
  return out;
}

Vec Apply(const std::vector<Vec>& w, const Vec& x) {
  Vec y(w.size(), 0.0);
  for (size_t r = 0; r < w.size(); ++r) {
    for (size_t c = 0; c < x.size(); ++c) y[r] += w[r][c] * x[c];
  }
  return y;
}

// The spec's multi-head attention (section 8): h = 3 contiguous chunks of size d, score
// q_h . k_h / sqrt(d), softmax over `keys`, weighted sum of the values; heads concatenated.
Vec MultiHead(const std::vector<Vec>& wq, const std::vector<Vec>& wk, const std::vector<Vec>& wv,
              const Vec& query_in, const std::vector<Vec>& keys) {
  const Vec q = Apply(wq, query_in);
  const size_t d = q.size() / kHeads;
  std::vector<Vec> k, v;
  for (const auto& t : keys) {
    k.push_back(Apply(wk, t));
    v.push_back(Apply(wv, t));
  }
  Vec out(q.size(), 0.0);
  for (size_t h = 0; h < static_cast<size_t>(kHeads); ++h) {
    Vec score(keys.size());
    double top = -1e300, sum = 0;
    for (size_t j = 0; j < keys.size(); ++j) {
      score[j] = 0;
      for (size_t c = h * d; c < (h + 1) * d; ++c) score[j] += q[c] * k[j][c];
      score[j] /= std::sqrt(static_cast<double>(d));
      top = std::max(top, score[j]);
    }
    for (auto& s : score) sum += (s = std::exp(s - top));
    for (size_t j = 0; j < keys.size(); ++j) {
      for (size_t c = h * d; c < (h + 1) * d; ++c) out[c] += score[j] / sum * v[j][c];
    }
  }
  return out;
}

// Raw tokens [x, y, vx, vy, v, sin d, cos d, track] of aircraft i, and the Global z-scores of
// the first 7 (the abs_tokens statistics of the spec).
Vec Raw(const NetInput& in, int i) {
  Vec t(kTokenDim);
  for (int c = 0; c < kTokenDim; ++c) t[c] = in.x[0][i][c].item<double>();
  return t;
}
Vec Normalised(const NetSpec& spec, const Vec& raw) {
  Vec z(7);
  for (int c = 0; c < 7; ++c) z[c] = (raw[c] - spec.token_mean[c]) / spec.token_std[c];
  return z;
}

void ExpectRowNear(const torch::Tensor& got, int64_t row, const Vec& want, const char* what) {
  ASSERT_EQ(got.size(1), static_cast<int64_t>(want.size())) << what;
  for (size_t c = 0; c < want.size(); ++c) {
    EXPECT_NEAR(got[row][c].item<double>(), want[c], 2e-5 * (1 + std::abs(want[c])))
        << what << " row " << row << " column " << c;
  }
}

struct HandScene {
  explicit HandScene(pb::Architecture a) : fix(a, kN, pb::ATCENV, pb::LearnerConfig::ATCENV) {
    scene = HandBuiltScene();
    in = fix.featurizer->AllAircraft(std::span<const sim::Scene>(&scene, 1));
  }
  NetFixture fix;
  sim::Scene scene;
  NetInput in;
};

// Item 7: the actor's and V's query projects (x, y, vx, vy) only; Q's the 7 values and the
// action; keys and values are every aircraft's (x, y, vx, vy), the query aircraft's included.
TEST(AtcenvNetworksTest, AbsoluteTransformerQueriesAndKeysAsTheSpec) {
  HandScene s(pb::ABS_TRANSFORMER);
  torch::manual_seed(11);
  for (bool critic : {false, true}) {
    const auto enc = MakeEncoder(s.fix.spec, critic);
    {
      torch::NoGradGuard g;
      for (auto& p : enc->parameters()) p.normal_(0, 0.7);  // far from the init, so terms show
    }
    const auto wq = Weight(*enc, "w_q"), wk = Weight(*enc, "w_k"), wv = Weight(*enc, "w_v");
    ASSERT_EQ(wq[0].size(), critic ? 9u : 4u);
    const auto action =
        torch::tensor({0.5, -0.25, -0.9, 0.1, 0.3, 0.7}, torch::kFloat).view({3, 2});
    torch::NoGradGuard g;
    const auto out = enc->forward(s.in, critic ? action : torch::Tensor());
    for (int i = 0; i < kN; ++i) {
      const Vec state = Normalised(s.fix.spec, Raw(s.in, i));
      Vec qin(state.begin(), state.begin() + 4);
      Vec tail = state;
      if (critic) {
        qin = state;
        for (int c = 0; c < 2; ++c) qin.push_back(action[i][c].item<double>());
        tail = qin;
      }
      std::vector<Vec> keys;
      for (int j = 0; j < kN; ++j) {  // self included
        const Vec z = Normalised(s.fix.spec, Raw(s.in, j));
        keys.push_back(Vec(z.begin(), z.begin() + 4));
      }
      Vec want = MultiHead(wq, wk, wv, qin, keys);
      want.insert(want.end(), tail.begin(), tail.end());
      ExpectRowNear(out, i, want, critic ? "abs Q encoder" : "abs actor encoder");
    }
  }
}

// Items 8-11: pair tokens from differences of normalised (x, y, vx, vy), rotated
// counter-clockwise by pi/2 - psi_j (the key's track), key = [x'/r, y'/r, dvx', dvy',
// 1 / (1 + exp(-1 + 5 (r - 0.2)))] with r in normalised units; the query is the full 8-value
// token (raw psi_i last); the aircraft itself is not a key.
TEST(AtcenvNetworksTest, RelativeTransformerPairTokensAndQueryAsTheSpec) {
  HandScene s(pb::REL_TRANSFORMER);
  torch::manual_seed(12);
  const auto enc = MakeEncoder(s.fix.spec, false);
  {
    torch::NoGradGuard g;
    for (auto& p : enc->parameters()) p.normal_(0, 0.7);
  }
  const auto wq = Weight(*enc, "w_q"), wk = Weight(*enc, "w_k"), wv = Weight(*enc, "w_v");
  ASSERT_EQ(wq[0].size(), 8u);
  const auto prepared = enc->Prepare(s.in);
  torch::NoGradGuard g;
  const auto out = enc->forward(s.in, torch::Tensor());
  for (int i = 0; i < kN; ++i) {
    const Vec raw_i = Raw(s.in, i);
    Vec query = Normalised(s.fix.spec, raw_i);
    query.push_back(raw_i[7]);  // raw track
    std::vector<Vec> keys;
    for (int j = 0; j < kN; ++j) {
      if (j == i) continue;
      const Vec raw_j = Raw(s.in, j);
      const Vec zi = Normalised(s.fix.spec, raw_i), zj = Normalised(s.fix.spec, raw_j);
      const double th = M_PI / 2 - raw_j[7];
      const auto rot = [&](int c, double* u, double* v) {
        const double a = zj[c] - zi[c], b = zj[c + 1] - zi[c + 1];
        *u = a * std::cos(th) - b * std::sin(th);
        *v = a * std::sin(th) + b * std::cos(th);
      };
      double x, y, vx, vy;
      rot(0, &x, &y);
      rot(2, &vx, &vy);
      const double r = std::hypot(x, y);
      const Vec key = {x / r, y / r, vx, vy, 1.0 / (1.0 + std::exp(-1.0 + 5.0 * (r - 0.2)))};
      // The prepared pair token of (i, j) is the spec's; the aircraft itself is no key.
      for (int c = 0; c < 5; ++c) {
        EXPECT_NEAR(prepared->keys[i][j][c].item<double>(), key[c], 1e-5)
            << i << "," << j << " " << c;
      }
      keys.push_back(key);
    }
    EXPECT_FALSE(prepared->valid[i][i].item<bool>());
    Vec want = MultiHead(wq, wk, wv, query, keys);
    want.insert(want.end(), query.begin(), query.end());
    ExpectRowNear(out, i, want, "rel actor encoder");
  }
}

// Item 10 by itself: f = 0.5 at r = 0.4 normalised units, the logistic form (the paper's
// Eq. 5 without "1 +" would give 1).
TEST(AtcenvNetworksTest, DistanceMapIsLogisticInNormalisedUnits) {
  HandScene s(pb::REL_TRANSFORMER);
  // Aircraft 1 due east of 0 at 0.4 x-std; aircraft 2 far away.
  const double sx = s.fix.spec.token_std[0];
  s.scene.x[0] = 0;
  s.scene.y[0] = 0;
  s.scene.x[1] = 0.4 * sx;
  s.scene.y[1] = 0;
  s.in = s.fix.featurizer->AllAircraft(std::span<const sim::Scene>(&s.scene, 1));
  const auto p = MakeEncoder(s.fix.spec, false)->Prepare(s.in);
  EXPECT_NEAR(p->keys[0][1][4].item<double>(), 0.5, 1e-5);
  EXPECT_NEAR(p->keys[1][0][4].item<double>(), 0.5, 1e-5);
  // The direction is a unit vector whatever the distance.
  const auto dir = p->keys.slice(2, 0, 2);
  const auto norms = dir.pow(2).sum(-1).sqrt();
  const auto off_diagonal = p->valid;
  EXPECT_TRUE(torch::allclose(norms.masked_select(off_diagonal),
                              torch::ones_like(norms.masked_select(off_diagonal)), 0, 1e-5));
}

// Table V: the atcenv networks are the published ones, so their counts are the spec's
// (section 8.4: 72,084 and 73,234 actor parameters), closer to Table V than the clean set.
TEST(AtcenvNetworksTest, ParameterCountsAreThePublishedNetworks) {
  const auto params = [](pb::Architecture a, pb::LearnerConfig::Networks n) {
    return ParameterBytes(*Actor(NetFixture(a, 20, pb::ATCENV, n).spec)) / 4;
  };
  EXPECT_EQ(params(pb::ABS_TRANSFORMER, pb::LearnerConfig::ATCENV), 72084);
  EXPECT_EQ(params(pb::REL_TRANSFORMER, pb::LearnerConfig::ATCENV), 73234);
  EXPECT_EQ(params(pb::ABS_TRANSFORMER, pb::LearnerConfig::CLEAN), 72120);
  EXPECT_EQ(params(pb::REL_TRANSFORMER, pb::LearnerConfig::CLEAN), 71879);
  // FNNs are the same in both sets.
  EXPECT_EQ(params(pb::REL_FNN, pb::LearnerConfig::ATCENV),
            params(pb::REL_FNN, pb::LearnerConfig::CLEAN));
}

// The spec names the set, so weights and checkpoints of one set do not load into the other.
TEST(AtcenvNetworksTest, TheSpecNamesTheSetAndTheCriticActionScale) {
  const NetFixture clean(pb::REL_TRANSFORMER, 20, pb::ATCENV);
  const NetFixture atcenv(pb::REL_TRANSFORMER, 20, pb::ATCENV, pb::LearnerConfig::ATCENV);
  EXPECT_EQ(DescribeSpec(clean.spec).find("networks"), std::string::npos);
  EXPECT_NE(DescribeSpec(atcenv.spec).find("networks=atcenv"), std::string::npos);
  EXPECT_EQ(clean.spec.critic_train_action_scale, (std::array<float, 2>{1.f, 1.f}));
  EXPECT_FLOAT_EQ(atcenv.spec.critic_train_action_scale[0], 25.0 * M_PI / 180.0);
  EXPECT_FLOAT_EQ(atcenv.spec.critic_train_action_scale[1], 50.0);
}

}  // namespace
}  // namespace skysep::nets
