// Policies that act on every env of a VectorEngine in one call: the reference policies here,
// trained checkpoints in trained_policy.h. Not thread-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/sim/policy.h"
#include "common/sim/shield.h"
#include "python/engine.h"

namespace skysep::python {

class BatchPolicy {
 public:
  virtual ~BatchPolicy() = default;
  // Writes E x M x 2 actions in [-1, 1] for the engine's current scenes (zero for inactive
  // slots). Throws Error(kInvalidArgument) when the policy cannot act on this engine's
  // observations or profile.
  virtual void Act(VectorEngine& engine, double* actions) = 0;
};

// A policy with one sim::Policy per env, begun at each new episode of that env (MVP remembers
// conflicts across steps). Bound to the first engine it acts on; another engine rebinds it.
class PerEnvBatchPolicy : public BatchPolicy {
 public:
  void Act(VectorEngine& engine, double* actions) override;

 protected:
  // The policy of env e of `engine`.
  virtual std::unique_ptr<sim::Policy> Make(const VectorEngine& engine, int e) = 0;

 private:
  uint64_t bound_ = 0;  // VectorEngine::id()
  std::vector<std::unique_ptr<sim::Policy>> per_env_;
  std::vector<uint64_t> seen_;  // episode_index per env at its last BeginEpisode
};

// "no-drift", "random" (N(0, 0.33^2) per component; env e draws from seed + e) or any MVP
// name of sim::ParseMvpName ("mvp", "mvp:SECONDS[:MARGIN]", "mvp:bluesky", "mvp:bluesky-params").
// Throws Error(kInvalidArgument) naming the rule otherwise.
class ReferenceBatchPolicy : public PerEnvBatchPolicy {
 public:
  ReferenceBatchPolicy(const std::string& name, uint64_t seed);
  const std::string& name() const { return name_; }

 protected:
  std::unique_ptr<sim::Policy> Make(const VectorEngine& engine, int e) override;

 private:
  std::string name_;
  uint64_t seed_;
};

// `inner`'s actions, then, per env, MVP's resolution for the aircraft that sim::Shield finds
// heading for a loss of separation within horizon_s (`eval --policy shield:POLICY:T`). `inner`
// outlives it (the binding keeps it alive). Throws Error(kInvalidArgument) for a horizon
// outside (0, 3600] s or a name that is not an MVP's (mvp, mvp:SECONDS[:MARGIN]).
class ShieldBatchPolicy : public BatchPolicy {
 public:
  ShieldBatchPolicy(BatchPolicy* inner, const std::string& mvp, double horizon_s);
  void Act(VectorEngine& engine, double* actions) override;
  // Aircraft-steps overridden and decided since construction, all envs.
  int64_t overridden() const;
  int64_t decisions() const;
  double horizon_s() const { return horizon_s_; }
  const std::string& mvp() const { return mvp_name_; }

 private:
  BatchPolicy* inner_;
  std::string mvp_name_;
  sim::MvpOptions mvp_;
  double horizon_s_;
  uint64_t bound_ = 0;  // VectorEngine::id()
  std::vector<sim::Shield> per_env_;
  std::vector<uint64_t> seen_;
  int64_t overridden_before_ = 0, decisions_before_ = 0;  // of shields of earlier engines
};

// A trained checkpoint's actor (trained_policy.cc; LibTorch). Actions for all envs come from
// one batched forward pass.
std::unique_ptr<BatchPolicy> LoadTrainedPolicy(const std::string& path, bool deterministic,
                                               uint64_t seed);

}  // namespace skysep::python
