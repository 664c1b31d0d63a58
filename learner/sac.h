// Soft Actor-Critic with automatic entropy tuning, in one of two variants (learner.algorithm):
// twin Q critics with Polyak-averaged target critics (sac_twin_q), or the published code's
// Q1, Q2, V and target V (sac_value, spec section 7.5). Data (networks, optimiser states, log
// alpha, counters) and one operation, Update.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <torch/torch.h>

#include "common/nets/networks.h"
#include "learner/collective.h"
#include "common/nets/precision.h"
#include "common/nets/tensor_io.h"
#include "common/nets/weights.h"
#include "proto/config.pb.h"

namespace skysep::learner {

// A batch of R transitions. Actions are the actor's [-1, 1] outputs.
struct Batch {
  nets::NetInput obs, next_obs;
  torch::Tensor action;    // (R, 2)
  torch::Tensor reward;    // (R, 1)
  torch::Tensor not_done;  // (R, 1): 0 only for a true terminal state (never in this MDP)
  // The policy's standard normal draws (R, 2) for a' ~ pi(s') and a ~ pi(s); drawn from the
  // torch generator when undefined (always, but in tests that fix them per row).
  torch::Tensor noise_next, noise_fresh;
  // Set by Sac::Update: `action` scaled by NetSpec::critic_train_action_scale.
  torch::Tensor train_action;
};

struct UpdateMetrics {
  double critic_loss = 0;  // mean of the two Q losses
  double value_loss = 0;   // sac_value: V's loss
  double actor_loss = 0;
  double alpha_loss = 0;
  double alpha = 0;    // after the update
  double entropy = 0;  // -mean log pi of the batch's fresh actions
  double q_mean = 0;   // mean Q1(s, a) of the batch
  double actor_grad_norm = 0;
  double critic_grad_norm = 0;
};

// Not thread-safe.
class Sac {
 public:
  // Resolves config.precision() on this machine (DetectBf16Support) and logs the choice.
  Sac(const pb::LearnerConfig& config, const nets::NetSpec& spec);
  Sac(const pb::LearnerConfig& config, const nets::NetSpec& spec,
      const nets::PrecisionChoice& precision);

  // One gradient step of the critics, the actor and alpha, then one Polyak update. Throws
  // Error(kDiverged) before an optimiser step whose loss or gradient is not finite, so the
  // networks keep their last finite values. With a collective, `batch` is this rank's share:
  // before each optimiser step the gradients (and losses) are averaged over the union of the
  // ranks' rows, in two all-reduces (the critics; the actor and alpha), so every rank takes the
  // same step; the losses reported are the union's.
  UpdateMetrics Update(const Batch& batch);
  // The factor on the encoders' (attention or GRU) learning rates from the next update on
  // (learner.attention_lr_*: EncoderLrScale); 1 at construction. Not saved in checkpoints: the
  // loop sets it from the episode count before each update.
  void set_encoder_lr_scale(double scale) { encoder_lr_scale_ = scale; }
  double encoder_lr_scale() const { return encoder_lr_scale_; }
  // Data-parallel learners; nullptr (the default) trains alone. Not owned.
  void set_collective(Collective* collective) { collective_ = collective; }

  // Every learnable tensor, optimiser state and the update count as a tensor table
  // (common/nets/tensor_io.h): what checkpoints and data-parallel ranks carry. LoadFromString
  // throws what nets::LoadNamedTensors throws (another network: kInvalidArgument; damaged:
  // kCorrupt; a non-finite value: kInvalidArgument), naming `source`; on an error nothing
  // changed.
  std::string SaveToString() const;
  void LoadFromString(std::string_view bytes, const std::string& source = "SAC state");
  // The tensors SaveToString writes, in order: names, dtypes, shapes.
  std::vector<TensorSpec> StateSpecs() const;
  // FNV-1a of each network's parameters' bytes, in NetworkNames() order ("log_alpha" last).
  std::vector<int64_t> Checksums() const;
  // The variant's networks: actor, q1, q2, q1_target, q2_target (sac_twin_q) or actor, q1, q2,
  // v, v_target (sac_value); then "log_alpha".
  std::vector<std::string> NetworkNames() const;
  // Every network's parameters in NetworkNames() order, log alpha last.
  std::vector<torch::Tensor> AllParameters() const;
  // The first network parameter (or log alpha) holding a non-finite value, "net.name"; "" when
  // all are finite.
  std::string NonFiniteParameter() const;

  nets::Actor actor() const { return actor_; }
  const nets::NetSpec& spec() const { return spec_; }
  int64_t updates() const { return updates_; }
  const nets::PrecisionChoice& precision() const { return precision_; }
  double alpha() const;

 private:
  pb::LearnerConfig config_;
  nets::NetSpec spec_;
  nets::PrecisionChoice precision_;
  nets::Actor actor_{nullptr};
  nets::Critic q1_{nullptr}, q2_{nullptr}, q1_target_{nullptr}, q2_target_{nullptr};
  nets::Value v_{nullptr}, v_target_{nullptr};  // sac_value only
  torch::Tensor log_alpha_;
  std::unique_ptr<torch::optim::Adam> actor_opt_, critic_opt_, alpha_opt_, value_opt_;
  int64_t updates_ = 0;
  double encoder_lr_scale_ = 1;
  Collective* collective_ = nullptr;

  UpdateMetrics UpdateTwinQ(const Batch& b, double rows);
  UpdateMetrics UpdateValue(const Batch& b, double rows);
  // The variant's networks, named as in NetworkNames().
  std::vector<std::pair<std::string, torch::nn::Module*>> Networks() const;
  // The optimisers, named as in the tensor table.
  std::vector<std::pair<std::string, torch::optim::Optimizer*>> Optimizers() const;
  std::vector<nets::NamedTensor> StateTensors(std::vector<torch::Tensor>* counters) const;
};

// Copies `source`'s parameters and buffers into `target` (same architecture).
void HardUpdate(torch::nn::Module& target, const torch::nn::Module& source);
// target <- tau * source + (1 - tau) * target, parameters only.
void PolyakUpdate(torch::nn::Module& target, const torch::nn::Module& source, double tau);

}  // namespace skysep::learner
