#include "actor/torch_policy.h"

#include "common/error.h"

namespace skysep::actor {

TorchPolicy::TorchPolicy(nets::Actor actor, const nets::Featurizer* featurizer, bool deterministic)
    : actor_(std::move(actor)), featurizer_(featurizer), deterministic_(deterministic) {}

void TorchPolicy::Act(const sim::Scene& scene, const sim::Kinematics&, std::span<double> actions) {
  ActBatch(std::span<const sim::Scene>(&scene, 1), actions);
}

void TorchPolicy::ActBatch(std::span<const sim::Scene> scenes, std::span<double> actions) {
  torch::NoGradGuard no_grad;
  const bool was_training = actor_->is_training();
  actor_->eval();
  const nets::NetInput in = featurizer_->AllAircraft(scenes);
  const auto out = actor_->forward(in, deterministic_).action.contiguous();
  if (was_training) actor_->train();
  SKYSEP_CHECK(static_cast<size_t>(out.numel()) == actions.size(), "action buffer size");
  const float* a = out.data_ptr<float>();
  for (size_t k = 0; k < actions.size(); ++k) actions[k] = a[k];
}

}  // namespace skysep::actor
