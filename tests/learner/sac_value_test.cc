// learner.algorithm = sac_value, the published code's SAC (spec section 7.5), against the
// update computed here from its formulas on a tiny batch: 2 aircraft, 3 joint steps.
#include <gtest/gtest.h>

#include "learner/sac.h"
#include "tests/common/nets/nets_test_util.h"

namespace skysep::learner {
namespace {

using nets::testing::NetFixture;

// Copies `values` (in order) into `m`'s parameters; returns how many it took.
size_t Assign(torch::nn::Module& m, const std::vector<torch::Tensor>& values, size_t at) {
  torch::NoGradGuard g;
  for (auto& p : m.parameters()) p.copy_(values[at++]);
  return at;
}

// Adam's first step from zero state: p - lr g / (|g| + eps).
torch::Tensor AdamFirstStep(const torch::Tensor& p, const torch::Tensor& g, double lr) {
  return p - lr * g / (g.abs() + 1e-8);
}

// Clean and atcenv networks (learner.networks): with atcenv, the Q critics are trained on the
// buffer actions in environment units (rad, m/s; spec 7.6) and queried with [-1, 1] actions.
class SacValueTest : public ::testing::TestWithParam<pb::LearnerConfig::Networks> {};

TEST_P(SacValueTest, OneUpdateMatchesTheSpecsFormulasByHand) {
  NetFixture s(pb::REL_FNN, /*n=*/2,
               GetParam() == pb::LearnerConfig::ATCENV ? pb::ATCENV : pb::PAPER, GetParam());
  nets::NetSpec spec = s.spec;
  spec.hidden = 8;
  pb::LearnerConfig c;
  c.set_algorithm(pb::SAC_VALUE);
  c.set_actor_lr(3e-4);
  c.set_critic_lr(3e-3);
  c.set_critic_v_lr(2e-3);  // differs from critic_lr, so each network's rate is checked
  c.set_alpha_lr(3e-4);
  c.set_gamma(0.9);
  torch::manual_seed(5);
  Sac sac(c, spec, nets::PrecisionChoice{false, "test"});
  EXPECT_EQ(sac.NetworkNames(),
            (std::vector<std::string>{"actor", "q1", "q2", "v", "v_target", "log_alpha"}));

  std::vector<sim::Scene> now, next;
  for (int k = 0; k < 3; ++k) {
    now.push_back(s.Scene(20 + k));
    next.push_back(s.Scene(30 + k));
  }
  Batch b;
  b.obs = s.featurizer->AllAircraft(now);
  b.next_obs = s.featurizer->AllAircraft(next);
  ASSERT_EQ(b.obs.rows(), 6);
  torch::manual_seed(6);
  b.action = torch::rand({6, 2}) * 2 - 1;
  b.reward = -torch::rand({6, 1});
  b.not_done = torch::zeros({6, 1});  // ignored: the published code has no done mask
  b.noise_fresh = torch::randn({6, 2});

  // The networks as they are before the update.
  std::vector<torch::Tensor> before;
  for (const auto& p : sac.AllParameters()) before.push_back(p.detach().clone());
  nets::Actor actor(spec);
  nets::Critic q1(spec), q2(spec);
  nets::Value v(spec), v_bar(spec);
  size_t at = 0;
  at = Assign(*actor, before, at);
  at = Assign(*q1, before, at);
  at = Assign(*q2, before, at);
  at = Assign(*v, before, at);
  const size_t v_bar_at = at;
  at = Assign(*v_bar, before, at);
  ASSERT_EQ(at + 1, before.size());
  // V-bar starts from its own initialisation, not from V's.
  EXPECT_FALSE(torch::equal(v->parameters()[0], v_bar->parameters()[0]));

  // 1-2: alpha's loss -mean(exp(log alpha) (log pi - 2)), one Adam step from log alpha = 0.
  const auto fresh = actor->forward(b.obs, false, b.noise_fresh);
  const auto log_pi = fresh.log_prob.detach();
  const auto log_alpha = before.back();
  const auto g_alpha = -(log_alpha.exp() * (log_pi - 2.0)).mean().reshape({1});
  const auto log_alpha_new = AdamFirstStep(log_alpha, g_alpha, c.alpha_lr());
  const auto alpha = log_alpha_new.exp();
  // 3: y = r + gamma V-bar(s'), no done mask; Q losses on the buffer's actions (atcenv: in
  // environment units).
  const auto y = (b.reward + c.gamma() * v_bar->forward(b.next_obs)).detach();
  const auto trained_on = GetParam() == pb::LearnerConfig::ATCENV
                              ? b.action * torch::tensor({s.params.max_heading_change_rad,
                                                          s.params.max_speed_change_mps},
                                                         torch::kFloat)
                                               .view({1, 2})
                              : b.action;
  const auto q_loss = torch::mse_loss(q1->forward(b.obs, trained_on), y) +
                      torch::mse_loss(q2->forward(b.obs, trained_on), y);
  // 4: V towards min Q(s, a~pi) - alpha log pi.
  const auto q_pi = torch::min(q1->forward(b.obs, fresh.action), q2->forward(b.obs, fresh.action));
  const auto v_s = v->forward(b.obs);
  const auto v_loss = torch::mse_loss(v_s, (q_pi - alpha * fresh.log_prob).detach());
  // 5: the actor on alpha log pi - (min Q - V), V detached.
  const auto actor_loss = (alpha * fresh.log_prob - (q_pi - v_s.detach())).mean();
  const auto g_actor = torch::autograd::grad({actor_loss}, actor->parameters(), {}, true);
  auto critic_params = q1->parameters();
  for (const auto& p : q2->parameters()) critic_params.push_back(p);
  const auto g_q = torch::autograd::grad({q_loss}, critic_params, {}, true);
  const auto g_v = torch::autograd::grad({v_loss}, v->parameters(), {}, true);

  std::vector<torch::Tensor> expected;
  size_t k = 0;
  for (size_t i = 0; i < g_actor.size(); ++i, ++k)
    expected.push_back(AdamFirstStep(before[k], g_actor[i], c.actor_lr()));
  for (size_t i = 0; i < g_q.size(); ++i, ++k)
    expected.push_back(AdamFirstStep(before[k], g_q[i], c.critic_lr()));
  const size_t v_at = k;
  for (size_t i = 0; i < g_v.size(); ++i, ++k)
    expected.push_back(AdamFirstStep(before[k], g_v[i], c.critic_v_lr()));
  // V-bar's Polyak step follows V before V's own step.
  for (size_t i = 0; i < g_v.size(); ++i, ++k) {
    expected.push_back(c.tau() * before[v_at + i] + (1 - c.tau()) * before[v_bar_at + i]);
  }
  expected.push_back(log_alpha_new);
  ASSERT_EQ(expected.size(), before.size());

  const UpdateMetrics m = sac.Update(b);
  const auto after = sac.AllParameters();
  const auto names = sac.NetworkNames();
  for (size_t i = 0; i < after.size(); ++i) {
    EXPECT_TRUE(torch::allclose(after[i], expected[i], 1e-5, 1e-7))
        << "parameter " << i << ": max difference "
        << (after[i] - expected[i]).abs().max().item<double>();
  }
  EXPECT_NEAR(m.value_loss, v_loss.item<double>(), 1e-6 * std::abs(v_loss.item<double>()));
  EXPECT_NEAR(m.critic_loss, q_loss.item<double>() / 2, 1e-6 * std::abs(q_loss.item<double>()));
  EXPECT_NEAR(m.alpha, alpha.item<double>(), 1e-9);
  EXPECT_EQ(sac.updates(), 1);
}

INSTANTIATE_TEST_SUITE_P(Networks, SacValueTest,
                         ::testing::Values(pb::LearnerConfig::CLEAN, pb::LearnerConfig::ATCENV),
                         [](const auto& info) {
                           return std::string(nets::NetworksName(info.param));
                         });

// The twin-Q variant with atcenv networks trains its critics on environment-unit actions too:
// the reported Q(s, a) is Q1 of the scaled buffer action, not of the [-1, 1] one.
TEST(SacAtcenvTest, TwinQCriticsTrainOnEnvironmentUnitActions) {
  NetFixture s(pb::REL_FNN, /*n=*/2, pb::ATCENV, pb::LearnerConfig::ATCENV);
  nets::NetSpec spec = s.spec;
  spec.hidden = 8;
  torch::manual_seed(7);
  Sac sac(pb::LearnerConfig(), spec, nets::PrecisionChoice{false, "test"});
  std::vector<sim::Scene> now = {s.Scene(1), s.Scene(2)};
  Batch b;
  b.obs = s.featurizer->AllAircraft(now);
  b.next_obs = b.obs;
  b.action = torch::tensor({0.9, -0.8, 0.5, 0.7, -1.0, 0.2, 0.1, -0.4}, torch::kFloat).view({4, 2});
  b.reward = -torch::ones({4, 1});
  b.not_done = torch::ones({4, 1});
  std::vector<torch::Tensor> before;
  for (const auto& p : sac.AllParameters()) before.push_back(p.detach().clone());
  nets::Actor actor(spec);
  nets::Critic q1(spec);
  Assign(*q1, before, Assign(*actor, before, 0));
  double want = 0, unscaled = 0;
  {
    torch::NoGradGuard g;
    const auto scaled = b.action * torch::tensor({0.43633231f, 50.f}).view({1, 2});
    want = q1->forward(b.obs, scaled).mean().item<double>();
    unscaled = q1->forward(b.obs, b.action).mean().item<double>();
  }
  const double got = sac.Update(b).q_mean;
  EXPECT_NEAR(got, want, 1e-6 * (1 + std::abs(want)));
  EXPECT_GT(std::abs(got - unscaled), 1e-6);
}

// A checkpoint of the value variant holds V, V-bar and V's optimiser, and loads back.
TEST(SacValueSaveTest, SaveAndLoadRoundTripEveryNetwork) {
  NetFixture s(pb::REL_TRANSFORMER, /*n=*/3);
  pb::LearnerConfig c;
  c.set_algorithm(pb::SAC_VALUE);
  torch::manual_seed(1);
  Sac a(c, s.spec, nets::PrecisionChoice{false, "test"});
  torch::manual_seed(2);
  Sac b(c, s.spec, nets::PrecisionChoice{false, "test"});
  EXPECT_NE(a.Checksums(), b.Checksums());
  b.LoadFromString(a.SaveToString());
  EXPECT_EQ(a.Checksums(), b.Checksums());
  // A twin-Q learner cannot read it.
  Sac twin(pb::LearnerConfig(), s.spec, nets::PrecisionChoice{false, "test"});
  EXPECT_ANY_THROW(twin.LoadFromString(a.SaveToString()));
}

}  // namespace
}  // namespace skysep::learner
