// Network inputs from scenes: the one place that turns simulator state into tensors, shared by
// actor inference and the learner.
#pragma once

#include <span>

#include "common/nets/networks.h"
#include "common/sim/normalization.h"
#include "common/sim/scene.h"

namespace skysep::nets {

// The observation view an architecture reads.
sim::ObsView ViewOf(pb::Architecture a);

class Featurizer {
 public:
  // `normalizer` must outlive the Featurizer.
  Featurizer(pb::Architecture architecture, const sim::EnvParams& params,
             const sim::Normalizer& normalizer);

  // The NetSpec of networks that read this featurizer's inputs, in the given network set (its
  // atcenv critic action scale from the environment's action limits).
  NetSpec Spec(int64_t hidden,
               pb::LearnerConfig::Networks networks = pb::LearnerConfig::CLEAN) const;
  // The NetSpec of `learner` (its architecture must be this featurizer's): hidden, networks,
  // attention and attention_k.
  NetSpec Spec(const pb::LearnerConfig& learner) const;
  // Transformers: give every input the k nearest other aircraft of each row from the
  // simulator's pair index (NetInput::nearest), so that networks with attention_k <= k read
  // their keys in O(k) per row; 0 (the default) leaves them to the networks.
  void set_nearest_keys(int64_t k);
  // One output row per aircraft of every scene, scene by scene (joint steps, inference).
  NetInput AllAircraft(std::span<const sim::Scene> scenes) const;
  // One output row per scene, for aircraft agents[b] of scene b (agent rows).
  NetInput OneAircraft(std::span<const sim::Scene> scenes, std::span<const int> agents) const;

 private:
  NetInput Build(std::span<const sim::Scene> scenes, std::span<const int> agents) const;
  pb::Architecture architecture_;
  sim::EnvParams params_;
  const sim::Normalizer* normalizer_;
  sim::ObsView view_;
  int64_t width_;
  int64_t nearest_k_ = 0;
};

}  // namespace skysep::nets
