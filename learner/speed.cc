#include "learner/speed.h"

#include <algorithm>
#include <chrono>
#include <vector>

#include <torch/torch.h>

#include "common/nets/featurize.h"
#include "common/sim/normalization.h"
#include "common/sim/scenario.h"
#include "learner/sac.h"

namespace skysep::learner {
namespace {

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

double FnnUpdateFlops(double r, double d, double h) {
  const double actor = 2 * r * (d * h + h * h + 2 * h * 2);
  const double critic = 2 * r * ((d + 2) * h + h * h + h);
  const double target = actor + 2 * critic;
  const double critics = 2 * 3 * critic;
  const double actor_loss = (actor + 2 * critic) + 2 * actor + 2 * critic;
  return target + critics + actor_loss;
}

double MeasureGemmGflops(bool bf16, double seconds) {
  torch::NoGradGuard g;
  const auto dtype = bf16 ? torch::kBFloat16 : torch::kFloat;
  const auto a = torch::randn({2048, 256}).to(dtype);
  const auto b = torch::randn({256, 256}).to(dtype);
  auto c = torch::mm(a, b);
  for (int k = 0; k < 5; ++k) torch::mm_out(c, a, b);
  const double per_mm = 2.0 * 2048 * 256 * 256;
  int64_t n = 0;
  const double t0 = NowS();
  double t = t0;
  while (t - t0 < seconds) {
    for (int k = 0; k < 10; ++k) torch::mm_out(c, a, b);
    n += 10;
    t = NowS();
  }
  return n * per_mm / (t - t0) / 1e9;
}

double GemmBoundMs(double rows, double gflops) {
  return FnnUpdateFlops(rows, 18, 256) / (gflops * 1e9) * 1e3;
}

struct UpdateBench::Impl {
  sim::EnvParams params;
  std::unique_ptr<sim::Normalizer> norm;
  std::unique_ptr<nets::Featurizer> feat;
  Batch batch;
  std::unique_ptr<Sac> sac;
};

UpdateBench::UpdateBench(pb::Architecture a, pb::BatchMode mode, bool bf16, int batch_size)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  pb::EnvConfig env;
  m.params = sim::ResolveEnvParams(env);
  m.norm = std::make_unique<sim::Normalizer>(sim::LoadNormalizer(env, m.params));
  m.feat = std::make_unique<nets::Featurizer>(a, m.params, *m.norm);
  sim::Rng rng(1);
  std::vector<sim::Scene> s, s2;
  std::vector<int> agents;
  for (int k = 0; k < batch_size; ++k) {
    s.push_back(sim::GenerateScenario(m.params, &rng));
    s2.push_back(s.back());
    agents.push_back(k % m.params.num_aircraft);
  }
  const bool joint = mode == pb::JOINT_STEPS;
  m.batch.obs = joint ? m.feat->AllAircraft(s) : m.feat->OneAircraft(s, agents);
  m.batch.next_obs = joint ? m.feat->AllAircraft(s2) : m.feat->OneAircraft(s2, agents);
  const int64_t r = m.batch.obs.rows();
  torch::manual_seed(1);
  m.batch.action = torch::rand({r, 2}) * 2 - 1;
  m.batch.reward = -torch::rand({r, 1});
  m.batch.not_done = torch::ones({r, 1});
  nets::PrecisionChoice precision;
  precision.bf16 = bf16;
  m.sac = std::make_unique<Sac>(pb::LearnerConfig(), m.feat->Spec(256), precision);
}

UpdateBench::~UpdateBench() = default;

void UpdateBench::set_collective(Collective* collective) { impl_->sac->set_collective(collective); }

void UpdateBench::Update() { impl_->sac->Update(impl_->batch); }

double UpdateBench::MedianMs(int iterations, double min_seconds) {
  Update();
  std::vector<double> ms;
  const double start = NowS();
  while (static_cast<int>(ms.size()) < std::max(1, iterations) ||
         (NowS() - start < min_seconds && ms.size() < 1000)) {
    const double t0 = NowS();
    Update();
    ms.push_back((NowS() - t0) * 1e3);
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

int64_t UpdateBench::rows() const { return impl_->batch.obs.rows(); }

}  // namespace skysep::learner
