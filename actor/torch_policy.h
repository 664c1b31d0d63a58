// A trained actor network as a sim::Policy, batched over many scenes.
#pragma once

#include <span>

#include "common/nets/featurize.h"
#include "common/sim/policy.h"

namespace skysep::actor {

// Runs the actor under NoGradGuard in eval mode. Stochastic (as the paper reports) unless
// `deterministic`. Not thread-safe.
class TorchPolicy : public sim::Policy {
 public:
  TorchPolicy(nets::Actor actor, const nets::Featurizer* featurizer, bool deterministic);
  void Act(const sim::Scene& scene, const sim::Kinematics& kin, std::span<double> actions) override;
  // Actions for every aircraft of every scene, scene by scene.
  void ActBatch(std::span<const sim::Scene> scenes, std::span<double> actions);
  // The network it runs (weights load into it in place).
  nets::Actor* mutable_actor() { return &actor_; }

 private:
  nets::Actor actor_;
  const nets::Featurizer* featurizer_;
  bool deterministic_;
};

}  // namespace skysep::actor
