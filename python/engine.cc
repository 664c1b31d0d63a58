#include "python/engine.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <limits>
#include <mutex>

#include <fmt/format.h>

#include "common/config.h"
#include "common/error.h"

namespace skysep::python {

Observation ParseObservation(const std::string& name) {
  if (name == "abs-fnn") return Observation::kAbsFnn;
  if (name == "rel-fnn") return Observation::kRelFnn;
  if (name == "abs-transformer") return Observation::kAbsTransformer;
  if (name == "rel-transformer") return Observation::kRelTransformer;
  if (name == "rel-gru") return Observation::kRelGru;
  throw Error(ErrorCode::kInvalidArgument,
              "observation = '" + name +
                  "': must be rel-fnn, abs-fnn, rel-transformer, abs-transformer or rel-gru");
}

const char* ObservationName(Observation o) {
  switch (o) {
    case Observation::kAbsFnn:
      return "abs-fnn";
    case Observation::kRelFnn:
      return "rel-fnn";
    case Observation::kAbsTransformer:
      return "abs-transformer";
    case Observation::kRelTransformer:
      return "rel-transformer";
    case Observation::kRelGru:
      return "rel-gru";
  }
  return "?";
}

bool IsTokens(Observation o) {
  return o == Observation::kAbsTransformer || o == Observation::kRelTransformer ||
         o == Observation::kRelGru;
}

sim::ObsView ViewOf(Observation o) {
  switch (o) {
    case Observation::kAbsFnn:
      return sim::ObsView::kAbsFnn;
    case Observation::kRelFnn:
      return sim::ObsView::kRelFnn;
    case Observation::kAbsTransformer:
      return sim::ObsView::kAbsTokens;
    case Observation::kRelTransformer:
    case Observation::kRelGru:
      return sim::ObsView::kRelTokens;
  }
  return sim::ObsView::kRelFnn;
}

// ---- WorkerPool ---------------------------------------------------------------------------------

struct WorkerPool::Shared {
  std::mutex mu;
  std::condition_variable start, finished;
  const std::function<void(int)>* fn = nullptr;
  int n = 0;
  int next = 0;     // next index to claim
  int running = 0;  // workers inside the current job
  uint64_t generation = 0;
  bool stop = false;
  std::exception_ptr error;

  // Claims and runs indices until none is left.
  void Drain(std::unique_lock<std::mutex>& lock) {
    while (next < n) {
      const int i = next++;
      lock.unlock();
      try {
        (*fn)(i);
      } catch (...) {
        lock.lock();
        if (!error) error = std::current_exception();
        continue;
      }
      lock.lock();
    }
  }
};

WorkerPool::WorkerPool(int threads) : shared_(std::make_unique<Shared>()) {
  for (int t = 1; t < threads; ++t) {
    workers_.emplace_back([s = shared_.get()] {
      std::unique_lock<std::mutex> lock(s->mu);
      uint64_t seen = 0;
      for (;;) {
        s->start.wait(lock, [&] { return s->stop || s->generation != seen; });
        if (s->stop) return;
        seen = s->generation;
        ++s->running;
        s->Drain(lock);
        if (--s->running == 0) s->finished.notify_all();
      }
    });
  }
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(shared_->mu);
    shared_->stop = true;
  }
  shared_->start.notify_all();
  for (auto& w : workers_) w.join();
}

void WorkerPool::For(int n, const std::function<void(int)>& fn) {
  if (workers_.empty() || n <= 1) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  Shared& s = *shared_;
  std::unique_lock<std::mutex> lock(s.mu);
  s.fn = &fn;
  s.n = n;
  s.next = 0;
  s.error = nullptr;
  ++s.generation;
  s.start.notify_all();
  s.Drain(lock);
  s.finished.wait(lock, [&] { return s.running == 0; });
  s.fn = nullptr;
  s.n = 0;
  if (s.error) std::rethrow_exception(s.error);
}

// ---- VectorEngine -------------------------------------------------------------------------------

VectorEngine::VectorEngine(const pb::Config& config, Observation observation, int num_envs,
                           int num_threads)
    : config_(config),
      observation_(observation),
      pool_((num_threads >= 1 && num_threads <= 256) ? num_threads : 1) {
  ConfigErrors errors;
  errors.Require(num_envs >= 1 && num_envs <= 65536, "num_envs", num_envs, "must be in [1, 65536]");
  errors.Require(num_threads >= 1 && num_threads <= 256, "num_threads", num_threads,
                 "must be in [1, 256]");
  RequireFiniteNumbers(config_.env(), &errors);
  errors.ThrowIfAny();
  sim::FillProfileDefaults(config_.mutable_env());
  params_ = sim::ResolveEnvParams(config_.env());
  normalizer_ = std::make_unique<sim::Normalizer>(sim::LoadNormalizer(config_.env(), params_));
  width_ = sim::ObsWidth(ViewOf(observation_), params_);
  if (IsTokens(observation_)) {
    // The transformers normalise their raw tokens with the absolute tokens' scaling (NetSpec's
    // token_mean / token_std) and read the track raw.
    const sim::ColumnScaling& tok = normalizer_->For(sim::ObsView::kAbsTokens);
    token_mean_.assign(static_cast<size_t>(width_), 0.f);
    token_inv_std_.assign(static_cast<size_t>(width_), 1.f);
    std::copy_n(tok.mean.begin(), 7, token_mean_.begin());
    std::copy_n(tok.inv_std.begin(), 7, token_inv_std_.begin());
  }
  static std::atomic<uint64_t> next_id{1};
  id_ = next_id++;
  for (int e = 0; e < num_envs; ++e) envs_.push_back(nullptr);
  episode_index_.assign(static_cast<size_t>(num_envs), 0);
  trajectories_.resize(static_cast<size_t>(num_envs));
  Seed(static_cast<uint64_t>(config_.run().seed()));
}

std::vector<std::string> VectorEngine::feature_names() const {
  return sim::ObsFeatureNames(ViewOf(observation_), params_);
}

void VectorEngine::Normalization(std::vector<float>* mean, std::vector<float>* std) const {
  if (IsTokens(observation_)) {
    *mean = token_mean_;
    std->clear();
    for (const float inv : token_inv_std_) std->push_back(1.f / inv);
    return;
  }
  const sim::ColumnScaling& c = normalizer_->For(ViewOf(observation_));
  *mean = c.mean;
  std->clear();
  for (const float inv : c.inv_std) std->push_back(1.f / inv);
}

void VectorEngine::Seed(uint64_t seed) {
  for (size_t e = 0; e < envs_.size(); ++e) {
    envs_[e] = std::make_unique<sim::Env>(params_, sim::EnvSeed(seed, 0, e));
  }
}

void VectorEngine::ResetAll() {
  pool_.For(num_envs(), [this](int e) { ResetEnv(e); });
}

void VectorEngine::ResetEnv(int e) {
  envs_[e]->Reset();
  ++episode_index_[e];
  trajectories_[e].clear();
}

void VectorEngine::ResetEnvTo(int e, const sim::Scene& scene) {
  envs_[e]->ResetTo(scene);
  ++episode_index_[e];
  trajectories_[e].clear();
}

void VectorEngine::ResetEnvs(const uint8_t* reset, float* obs) {
  const size_t stride = static_cast<size_t>(max_aircraft()) * width_;
  pool_.For(num_envs(), [&](int e) {
    if (!reset[e]) return;
    ResetEnv(e);
    WriteObservation(e, obs + e * stride);
  });
}

void VectorEngine::Check(int e) const {
  if (episode_index_[e] == 0) {
    throw Error(ErrorCode::kInvalidArgument,
                "the environment has no scenario yet: call reset() first");
  }
}

void VectorEngine::WriteObservation(int e, float* obs) const {
  Check(e);
  const sim::Env& env = *envs_[e];
  const int n = env.num_aircraft(), m = max_aircraft();
  const std::span<float> rows(obs, static_cast<size_t>(n) * width_);
  sim::BuildObservation(ViewOf(observation_), params_, env.scene(), env.kinematics(), rows);
  if (IsTokens(observation_)) {
    for (int i = 0; i < n; ++i) {
      float* r = obs + static_cast<size_t>(i) * width_;
      for (int c = 0; c < width_; ++c) r[c] = (r[c] - token_mean_[c]) * token_inv_std_[c];
    }
  } else {
    normalizer_->For(ViewOf(observation_)).Apply(rows);
  }
  std::fill(obs + static_cast<size_t>(n) * width_, obs + static_cast<size_t>(m) * width_, 0.f);
}

void VectorEngine::WriteObservations(float* obs) const {
  const size_t stride = static_cast<size_t>(max_aircraft()) * width_;
  pool_.For(num_envs(), [&](int e) { WriteObservation(e, obs + e * stride); });
}

void VectorEngine::WriteActive(uint8_t* active) const {
  const int m = max_aircraft();
  for (int e = 0; e < num_envs(); ++e) {
    const int n = envs_[e]->num_aircraft();
    std::fill_n(active + static_cast<size_t>(e) * m, n, 1);
    std::fill_n(active + static_cast<size_t>(e) * m + n, m - n, 0);
  }
}

void VectorEngine::WriteAgentTokens(int e, float* tokens, uint8_t* mask) const {
  SKYSEP_CHECK(IsTokens(observation_), "WriteAgentTokens needs a token observation");
  const int n = envs_[e]->num_aircraft(), m = max_aircraft(), w = width_;
  std::vector<float> scene(static_cast<size_t>(m) * w);
  WriteObservation(e, scene.data());
  std::fill_n(tokens, static_cast<size_t>(m) * m * w, 0.f);
  std::fill_n(mask, static_cast<size_t>(m) * m, 0);
  for (int i = 0; i < n; ++i) {
    float* out = tokens + static_cast<size_t>(i) * m * w;
    std::copy_n(scene.data() + static_cast<size_t>(i) * w, w, out);
    int row = 1;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      std::copy_n(scene.data() + static_cast<size_t>(j) * w, w,
                  out + static_cast<size_t>(row++) * w);
    }
    std::fill_n(mask + static_cast<size_t>(i) * m, n, 1);
  }
}

void VectorEngine::Step(const double* actions, const StepArrays& out) {
  const int m = max_aircraft();
  for (int e = 0; e < num_envs(); ++e) {
    Check(e);
    const sim::Env& env = *envs_[e];
    if (env.done()) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("env {}: the episode is over ({} of {} steps); call reset() first", e,
                              env.step_index(), params_.episode_steps));
    }
    const double* a = actions + static_cast<size_t>(e) * m * 2;
    for (int i = 0; i < env.num_aircraft(); ++i) {
      if (!std::isfinite(a[2 * i]) || !std::isfinite(a[2 * i + 1])) {
        throw Error(ErrorCode::kInvalidArgument,
                    fmt::format("action of aircraft_{} (env {}) = ({}, {}): every action must be "
                                "finite (heading change, speed change in [-1, 1])",
                                i, e, a[2 * i], a[2 * i + 1]));
      }
    }
  }
  pool_.For(num_envs(), [&](int e) {
    sim::Env& env = *envs_[e];
    const int n = env.num_aircraft();
    env.Step(std::span<const double>(actions + static_cast<size_t>(e) * m * 2,
                                     static_cast<size_t>(2 * n)));
    const size_t row = static_cast<size_t>(e) * m;
    const sim::Kinematics& kin = env.kinematics();
    const std::span<const float> r = env.rewards();
    for (int i = 0; i < n; ++i) {
      int nearest_j;
      double nearest;  // infinity when alone
      kin.near.Nearest(i, 1, &nearest_j, &nearest);
      if (out.rewards) out.rewards[row + i] = r[static_cast<size_t>(i)];
      if (out.intrusion) out.intrusion[row + i] = nearest < params_.separation_m ? 1 : 0;
      if (out.nearest_m) out.nearest_m[row + i] = static_cast<float>(nearest);
      if (out.drift_deg) out.drift_deg[row + i] = static_cast<float>(kin.drift[i] * 180.0 / M_PI);
    }
    for (int i = n; i < m; ++i) {
      if (out.rewards) out.rewards[row + i] = 0.f;
      if (out.intrusion) out.intrusion[row + i] = 0;
      if (out.nearest_m) out.nearest_m[row + i] = 0.f;
      if (out.drift_deg) out.drift_deg[row + i] = 0.f;
    }
    if (record_) trajectories_[e].push_back(env.scene());
    if (out.done) out.done[e] = env.done() ? 1 : 0;
    if (out.obs) WriteObservation(e, out.obs + row * width_);
  });
}

}  // namespace skysep::python
