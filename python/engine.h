// The engine behind the Python package: E independent environments stepped in one call, with
// observations, rewards and per-aircraft facts written straight into caller-owned row-major
// arrays (numpy buffers, so nothing is copied on the way to Python). Torch-free.
//
// Layout: E envs x M aircraft slots, M = the largest aircraft count of the config (with mixed
// traffic an env's current count n may be smaller; slots n..M-1 are zero / false / inactive).
#pragma once

#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/sim/env.h"
#include "common/sim/normalization.h"
#include "common/sim/observation.h"
#include "proto/config.pb.h"

namespace skysep::python {

// The observation a Python env publishes: one of the four methods' views, normalised as in
// training (FNN views by the env's normalisation; token views: the 7 absolute values by the
// transformers' token scaling, the relative transformer's track column raw, as the networks
// read them).
// rel-gru reads the rel-transformer's tokens under its own name (a policy names its observation).
enum class Observation { kAbsFnn, kRelFnn, kAbsTransformer, kRelTransformer, kRelGru };
// "abs-fnn", "rel-fnn", "abs-transformer", "rel-transformer"; throws Error(kInvalidArgument).
Observation ParseObservation(const std::string& name);
const char* ObservationName(Observation o);
bool IsTokens(Observation o);
sim::ObsView ViewOf(Observation o);

// Runs fn(i) for i in [0, n) on `threads` threads (the caller's included), returning when all
// are done; the first exception thrown is rethrown. One For at a time (not reentrant).
class WorkerPool {
 public:
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  void For(int n, const std::function<void(int)>& fn);
  int threads() const { return static_cast<int>(workers_.size()) + 1; }

 private:
  struct Shared;
  std::unique_ptr<Shared> shared_;
  std::vector<std::thread> workers_;
};

// What Step writes, each E x M unless noted.
struct StepArrays {
  float* rewards = nullptr;      // r_i of the step
  uint8_t* intrusion = nullptr;  // 1 when another aircraft is closer than the separation
  float* nearest_m = nullptr;    // distance to the nearest other aircraft, m (inf when alone)
  float* drift_deg = nullptr;    // bearing to target minus track, degrees, in (-180, 180]
  uint8_t* done = nullptr;       // E: the episode has reached its last step
  float* obs = nullptr;          // E x M x obs_width(): the post-step observations
};

class VectorEngine {
 public:
  // `config`'s env section defines the envs (validated: throws Error(kInvalidArgument) naming
  // every bad field); its run.seed seeds them until Seed is called. 1 <= num_envs <= 65536,
  // 1 <= num_threads <= 256.
  VectorEngine(const pb::Config& config, Observation observation, int num_envs, int num_threads);

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int max_aircraft() const { return params_.num_aircraft; }
  int obs_width() const { return width_; }
  Observation observation() const { return observation_; }
  const sim::EnvParams& params() const { return params_; }
  const pb::Config& config() const { return config_; }
  std::vector<std::string> feature_names() const;
  // The per-column affine map of the observation: published = (raw - mean) / std (std 1 and
  // mean 0 for columns used raw).
  void Normalization(std::vector<float>* mean, std::vector<float>* std) const;

  // Env e's scenario stream becomes sim::EnvSeed(seed, 0, e) = seed + e (env 0's is the
  // stream of `skysep eval --seed seed`); no scenario is drawn.
  void Seed(uint64_t seed);
  // Draws the next scenario of every env (ResetAll) or of env e.
  void ResetAll();
  void ResetEnv(int e);
  // Starts env e's next episode from `scene` (sim::Env::ResetTo: at most max_aircraft()
  // aircraft, finite values); its scenario stream is not drawn from.
  void ResetEnvTo(int e, const sim::Scene& scene);
  // Resets every env e with reset[e] != 0 and writes its new observation into obs (E x M x
  // obs_width()); the other rows are left as they are.
  void ResetEnvs(const uint8_t* reset, float* obs);

  // obs: E x M x obs_width().
  void WriteObservations(float* obs) const;
  void WriteObservation(int e, float* obs) const;  // M x obs_width() for env e
  // active: E x M, 1 for the slots of aircraft in the current scenario.
  void WriteActive(uint8_t* active) const;
  // Token views, agent-centred for env e: tokens M x M x width, row i = aircraft i's view: its
  // own token first, then the others' in index order, zero padding; mask M x M likewise.
  void WriteAgentTokens(int e, float* tokens, uint8_t* mask) const;

  // actions: E x M x 2 (heading, speed change in [-1, 1]; values outside are clipped by the
  // dynamics). Each env is stepped and its outputs written in one pass (on the pool's threads).
  // Checks every active slot first and throws Error(kInvalidArgument) naming the aircraft, the env
  // and the value for a non-finite action, and for an env whose episode is over; nothing is stepped
  // then.
  void Step(const double* actions, const StepArrays& out);

  int num_aircraft(int e) const { return envs_[e]->num_aircraft(); }
  bool done(int e) const { return envs_[e]->done(); }
  int step_index(int e) const { return envs_[e]->step_index(); }
  // Counts the resets of env e (starting at 1 with its first scenario): a policy with memory
  // across steps begins an episode when it changes.
  uint64_t episode_index(int e) const { return episode_index_[e]; }
  sim::EpisodeMetrics episode_metrics(int e) const { return envs_[e]->episode_metrics(); }
  const sim::Env& env(int e) const { return *envs_[e]; }
  WorkerPool& pool() const { return pool_; }
  // With `on`, every env keeps the scenes of its current episode (for pictures of the
  // trajectories so far; costs a copy of each scene per step). Off by default.
  void set_record_trajectories(bool on) { record_ = on; }
  // The post-step scenes of env e's current episode, oldest first (empty unless recording).
  const std::vector<sim::Scene>& trajectory(int e) const { return trajectories_[e]; }
  // Unique among the engines of a process (a policy bound to one engine notices another).
  uint64_t id() const { return id_; }

 private:
  void Check(int e) const;
  uint64_t id_ = 0;
  pb::Config config_;
  Observation observation_;
  sim::EnvParams params_;
  std::unique_ptr<sim::Normalizer> normalizer_;
  int width_ = 0;
  std::vector<float> token_mean_, token_inv_std_;  // token views: per column, track = (0, 1)
  std::vector<std::unique_ptr<sim::Env>> envs_;
  std::vector<uint64_t> episode_index_;
  bool record_ = false;
  std::vector<std::vector<sim::Scene>> trajectories_;
  mutable WorkerPool pool_;  // scratch of the const writers, like the arrays they fill
};

}  // namespace skysep::python
