#include "learner/sac.h"

#include <cmath>
#include <string_view>

#include <fmt/format.h>

#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"

namespace skysep::learner {
namespace {

double GradNorm(const std::vector<torch::Tensor>& params) {
  double sq = 0;
  for (const auto& p : params) {
    if (p.grad().defined()) sq += p.grad().pow(2).sum().item<double>();
  }
  return std::sqrt(sq);
}

void SetRequiresGrad(torch::nn::Module& m, bool on) {
  for (auto& p : m.parameters()) p.set_requires_grad(on);
}

// Stops an update before an optimiser step would write a non-finite value into the networks.
void RequireFinite(double v, const char* what, int64_t update) {
  if (!std::isfinite(v)) {
    throw Error(ErrorCode::kDiverged,
                fmt::format("SAC update {} diverged: {} = {}", update, what, v));
  }
}

std::vector<torch::Tensor> Concat(std::vector<torch::Tensor> a,
                                  const std::vector<torch::Tensor>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// Sums rows * gradient and rows * loss over the ranks, then divides by the rows of all ranks:
// each rank then holds the gradient and loss of the mean over the union of their batches. One
// flat all-reduce for all of `params` and `losses`.
void AverageOverRanks(Collective* c, const std::vector<torch::Tensor>& params,
                      std::vector<double>* losses, double rows) {
  std::vector<torch::Tensor> parts;
  parts.reserve(params.size() + 1);
  for (const auto& p : params) {
    parts.push_back(p.grad().defined() ? p.grad().reshape({-1}) * rows
                                       : torch::zeros({p.numel()}, torch::kFloat32));
  }
  std::vector<float> tail;
  for (double l : *losses) tail.push_back(static_cast<float>(l * rows));
  tail.push_back(static_cast<float>(rows));
  parts.push_back(torch::tensor(tail, torch::kFloat32));
  auto flat = torch::cat(parts);
  c->AllReduceSum(flat);
  const double total = flat[flat.numel() - 1].item<double>();
  flat.div_(total);
  torch::NoGradGuard g;
  int64_t at = 0;
  for (const auto& p : params) {
    const auto n = p.numel();
    if (p.grad().defined()) p.mutable_grad().copy_(flat.narrow(0, at, n).view_as(p));
    at += n;
  }
  for (size_t k = 0; k < losses->size(); ++k) {
    (*losses)[k] = flat[at + static_cast<int64_t>(k)].item<double>();
  }
}

// The parameters of `m`'s encoder (attention or GRU weights).
std::vector<torch::Tensor> EncoderParameters(const torch::nn::Module& m) {
  std::vector<torch::Tensor> out;
  for (const auto& p : m.named_parameters()) {
    if (p.key().rfind("encoder.", 0) == 0) out.push_back(p.value());
  }
  return out;
}

// opt's step, with the step of the `encoder` parameters multiplied by `scale`: exactly Adam's
// step at learning rate scale * lr for them (Adam's step is proportional to its learning rate;
// its moments do not depend on it), so a checkpoint keeps one parameter group per optimiser.
void StepScaled(torch::optim::Optimizer* opt, const std::vector<torch::Tensor>& encoder,
                double scale) {
  if (scale == 1 || encoder.empty()) {
    opt->step();
    return;
  }
  torch::NoGradGuard g;
  std::vector<torch::Tensor> before;
  before.reserve(encoder.size());
  for (const auto& p : encoder) before.push_back(p.detach().clone());
  opt->step();
  for (size_t i = 0; i < encoder.size(); ++i) {
    encoder[i].copy_(before[i].add_(encoder[i] - before[i], scale));
  }
}

}  // namespace

void HardUpdate(torch::nn::Module& target, const torch::nn::Module& source) {
  torch::NoGradGuard g;
  auto t = target.named_parameters();
  for (const auto& p : source.named_parameters()) t[p.key()].copy_(p.value());
  auto tb = target.named_buffers();
  for (const auto& b : source.named_buffers()) tb[b.key()].copy_(b.value());
}

void PolyakUpdate(torch::nn::Module& target, const torch::nn::Module& source, double tau) {
  torch::NoGradGuard g;
  auto t = target.named_parameters();
  for (const auto& p : source.named_parameters()) t[p.key()].mul_(1.0 - tau).add_(p.value(), tau);
}

Sac::Sac(const pb::LearnerConfig& config, const nets::NetSpec& spec)
    : Sac(config, spec, nets::ResolvePrecision(config.precision(), nets::DetectBf16Support())) {
  log::Get("learner")->info("learner precision: {} ({})", precision_.name(), precision_.reason);
}

Sac::Sac(const pb::LearnerConfig& config, const nets::NetSpec& spec,
         const nets::PrecisionChoice& precision)
    : config_(config), spec_(spec), precision_(precision) {
  actor_ = nets::Actor(spec);
  q1_ = nets::Critic(spec);
  q2_ = nets::Critic(spec);
  if (config.algorithm() == pb::SAC_VALUE) {
    v_ = nets::Value(spec);
    // Not a copy of V: the published code's hard copy loads V-bar's own weights into itself.
    v_target_ = nets::Value(spec);
    for (auto& p : v_target_->parameters()) p.set_requires_grad(false);
    value_opt_ = std::make_unique<torch::optim::Adam>(
        v_->parameters(), torch::optim::AdamOptions(config.critic_v_lr()));
  } else {
    q1_target_ = nets::Critic(spec);
    q2_target_ = nets::Critic(spec);
    HardUpdate(*q1_target_, *q1_);
    HardUpdate(*q2_target_, *q2_);
    for (auto& p : q1_target_->parameters()) p.set_requires_grad(false);
    for (auto& p : q2_target_->parameters()) p.set_requires_grad(false);
  }
  log_alpha_ = torch::zeros({1}, torch::requires_grad());
  actor_opt_ = std::make_unique<torch::optim::Adam>(actor_->parameters(),
                                                    torch::optim::AdamOptions(config.actor_lr()));
  critic_opt_ = std::make_unique<torch::optim::Adam>(Concat(q1_->parameters(), q2_->parameters()),
                                                     torch::optim::AdamOptions(config.critic_lr()));
  alpha_opt_ = std::make_unique<torch::optim::Adam>(std::vector<torch::Tensor>{log_alpha_},
                                                    torch::optim::AdamOptions(config.alpha_lr()));
}

std::vector<std::pair<std::string, torch::nn::Module*>> Sac::Networks() const {
  if (v_) {
    return {{"actor", actor_.ptr().get()},
            {"q1", q1_.ptr().get()},
            {"q2", q2_.ptr().get()},
            {"v", v_.ptr().get()},
            {"v_target", v_target_.ptr().get()}};
  }
  return {{"actor", actor_.ptr().get()},
          {"q1", q1_.ptr().get()},
          {"q2", q2_.ptr().get()},
          {"q1_target", q1_target_.ptr().get()},
          {"q2_target", q2_target_.ptr().get()}};
}

double Sac::alpha() const { return log_alpha_.exp().item<double>(); }

UpdateMetrics Sac::Update(const Batch& batch) {
  // The transformers' weight-free input work, once per input instead of once per network.
  Batch b = batch;
  b.obs = actor_->Prepare(batch.obs);
  b.next_obs = actor_->Prepare(batch.next_obs);
  // What the Q critics are trained on (atcenv networks: environment units, spec 7.6).
  const auto& scale = spec_.critic_train_action_scale;
  b.train_action = scale[0] == 1.f && scale[1] == 1.f
                       ? batch.action
                       : batch.action * torch::tensor({scale[0], scale[1]}).view({1, 2});
  const double rows = static_cast<double>(batch.action.size(0));
  return v_ ? UpdateValue(b, rows) : UpdateTwinQ(b, rows);
}

UpdateMetrics Sac::UpdateTwinQ(const Batch& b, double rows) {
  UpdateMetrics m;
  const auto alpha = log_alpha_.exp().detach();

  // Critics: y = r + gamma * not_done * (min Q_target(s', a') - alpha log pi(a'|s')).
  const bool bf16 = precision_.bf16;
  torch::Tensor y;
  {
    torch::NoGradGuard g;
    nets::LowPrecisionScope lp(bf16);
    const auto next = actor_->forward(b.next_obs, false, b.noise_next);
    const auto q_next = torch::min(q1_target_->forward(b.next_obs, next.action),
                                   q2_target_->forward(b.next_obs, next.action)) -
                        alpha * next.log_prob;
    y = b.reward + config_.gamma() * b.not_done * q_next;
  }
  torch::Tensor q1, q2;
  {
    nets::LowPrecisionScope lp(bf16);
    q1 = q1_->forward(b.obs, b.train_action);
    q2 = q2_->forward(b.obs, b.train_action);
  }
  const auto critic_loss = torch::mse_loss(q1, y) + torch::mse_loss(q2, y);
  critic_opt_->zero_grad();
  critic_loss.backward();
  std::vector<double> critic_losses{critic_loss.item<double>()};
  if (collective_ != nullptr) {
    AverageOverRanks(collective_, Concat(q1_->parameters(), q2_->parameters()), &critic_losses,
                     rows);
  }
  m.critic_grad_norm = GradNorm(Concat(q1_->parameters(), q2_->parameters()));
  const int64_t n = updates_ + 1;
  RequireFinite(critic_losses[0], "critic loss", n);
  RequireFinite(m.critic_grad_norm, "critic gradient norm", n);
  StepScaled(critic_opt_.get(), Concat(EncoderParameters(*q1_), EncoderParameters(*q2_)),
             encoder_lr_scale_);

  // Actor: minimise alpha log pi - min Q(s, a~pi). The critics' weights are frozen for this
  // backward pass: only the gradient through their inputs is needed.
  SetRequiresGrad(*q1_, false);
  SetRequiresGrad(*q2_, false);
  nets::ActorImpl::Output fresh;
  torch::Tensor q_pi;
  {
    nets::LowPrecisionScope lp(bf16);
    fresh = actor_->forward(b.obs, false, b.noise_fresh);
    q_pi = torch::min(q1_->forward(b.obs, fresh.action), q2_->forward(b.obs, fresh.action));
  }
  const auto actor_loss = (alpha * fresh.log_prob - q_pi).mean();
  actor_opt_->zero_grad();
  actor_loss.backward();
  SetRequiresGrad(*q1_, true);
  SetRequiresGrad(*q2_, true);

  // Temperature: towards the target entropy. Its gradient does not depend on the actor's step,
  // so both are averaged over the ranks in one all-reduce.
  const auto log_pi = fresh.log_prob.detach();
  const auto alpha_loss = -(log_alpha_ * (log_pi + config_.target_entropy())).mean();
  alpha_opt_->zero_grad();
  alpha_loss.backward();
  std::vector<double> losses{actor_loss.item<double>(), alpha_loss.item<double>()};
  if (collective_ != nullptr) {
    AverageOverRanks(collective_, Concat(actor_->parameters(), {log_alpha_}), &losses, rows);
  }
  m.actor_grad_norm = GradNorm(actor_->parameters());
  RequireFinite(losses[0], "actor loss", n);
  RequireFinite(m.actor_grad_norm, "actor gradient norm", n);
  RequireFinite(losses[1], "alpha loss", n);
  RequireFinite(log_alpha_.grad().item<double>(), "alpha gradient", n);
  StepScaled(actor_opt_.get(), EncoderParameters(*actor_), encoder_lr_scale_);
  alpha_opt_->step();

  PolyakUpdate(*q1_target_, *q1_, config_.tau());
  PolyakUpdate(*q2_target_, *q2_, config_.tau());
  ++updates_;

  m.critic_loss = critic_losses[0] / 2;
  m.actor_loss = losses[0];
  m.alpha_loss = losses[1];
  m.alpha = this->alpha();
  m.entropy = -log_pi.mean().item<double>();
  m.q_mean = q1.mean().item<double>();
  return m;
}

// The published code's update (spec section 7.5), every loss from this call's parameters but
// alpha, which is stepped first: alpha; Q1, Q2 towards r + gamma V-bar(s') (no done mask); V
// towards min Q(s, a~pi) - alpha log pi; the actor on alpha log pi - (min Q - V); then the
// actor's step, the Polyak step of V-bar towards V (before V's own step), the Q steps, V's step.
UpdateMetrics Sac::UpdateValue(const Batch& b, double rows) {
  UpdateMetrics m;
  const bool bf16 = precision_.bf16;
  const int64_t n = updates_ + 1;
  nets::ActorImpl::Output fresh;
  {
    nets::LowPrecisionScope lp(bf16);
    fresh = actor_->forward(b.obs, false, b.noise_fresh);
  }
  // Temperature: the published loss multiplies alpha itself (not log alpha) by the entropy gap.
  const auto log_pi = fresh.log_prob.detach();
  const auto alpha_loss = -(log_alpha_.exp() * (log_pi + config_.target_entropy())).mean();
  alpha_opt_->zero_grad();
  alpha_loss.backward();
  std::vector<double> alpha_losses{alpha_loss.item<double>()};
  if (collective_ != nullptr) AverageOverRanks(collective_, {log_alpha_}, &alpha_losses, rows);
  RequireFinite(alpha_losses[0], "alpha loss", n);
  RequireFinite(log_alpha_.grad().item<double>(), "alpha gradient", n);
  alpha_opt_->step();
  const auto alpha = log_alpha_.exp().detach();

  torch::Tensor y, q1, q2, q_pi, v;
  {
    torch::NoGradGuard g;
    nets::LowPrecisionScope lp(bf16);
    y = b.reward + config_.gamma() * v_target_->forward(b.next_obs);
  }
  {
    nets::LowPrecisionScope lp(bf16);
    q1 = q1_->forward(b.obs, b.train_action);
    q2 = q2_->forward(b.obs, b.train_action);
    v = v_->forward(b.obs);
  }
  // The actor's path through the critics; their weights take no gradient from it (the
  // published code clears it before their steps).
  SetRequiresGrad(*q1_, false);
  SetRequiresGrad(*q2_, false);
  {
    nets::LowPrecisionScope lp(bf16);
    q_pi = torch::min(q1_->forward(b.obs, fresh.action), q2_->forward(b.obs, fresh.action));
  }
  SetRequiresGrad(*q1_, true);
  SetRequiresGrad(*q2_, true);
  const auto q1_loss = torch::mse_loss(q1, y);
  const auto q2_loss = torch::mse_loss(q2, y);
  const auto v_loss = torch::mse_loss(v, (q_pi - alpha * fresh.log_prob).detach());
  const auto actor_loss = (alpha * fresh.log_prob - (q_pi - v.detach())).mean();
  actor_opt_->zero_grad();
  critic_opt_->zero_grad();
  value_opt_->zero_grad();
  actor_loss.backward();
  (q1_loss + q2_loss).backward();
  v_loss.backward();
  std::vector<double> losses{actor_loss.item<double>(), q1_loss.item<double>(),
                             q2_loss.item<double>(), v_loss.item<double>()};
  const auto critics = Concat(q1_->parameters(), q2_->parameters());
  if (collective_ != nullptr) {
    AverageOverRanks(collective_, Concat(Concat(actor_->parameters(), critics), v_->parameters()),
                     &losses, rows);
  }
  m.actor_grad_norm = GradNorm(actor_->parameters());
  m.critic_grad_norm = GradNorm(critics);
  RequireFinite(losses[0], "actor loss", n);
  RequireFinite(m.actor_grad_norm, "actor gradient norm", n);
  RequireFinite(losses[1] + losses[2], "critic loss", n);
  RequireFinite(m.critic_grad_norm, "critic gradient norm", n);
  RequireFinite(losses[3], "value loss", n);
  RequireFinite(GradNorm(v_->parameters()), "value gradient norm", n);
  StepScaled(actor_opt_.get(), EncoderParameters(*actor_), encoder_lr_scale_);
  PolyakUpdate(*v_target_, *v_, config_.tau());
  StepScaled(critic_opt_.get(), Concat(EncoderParameters(*q1_), EncoderParameters(*q2_)),
             encoder_lr_scale_);
  StepScaled(value_opt_.get(), EncoderParameters(*v_), encoder_lr_scale_);
  ++updates_;

  m.critic_loss = (losses[1] + losses[2]) / 2;
  m.value_loss = losses[3];
  m.actor_loss = losses[0];
  m.alpha_loss = alpha_losses[0];
  m.alpha = this->alpha();
  m.entropy = -log_pi.mean().item<double>();
  m.q_mean = q1.mean().item<double>();
  return m;
}

std::string Sac::NonFiniteParameter() const {
  torch::NoGradGuard g;
  for (const auto& [net, mod] : Networks()) {
    for (const auto& p : mod->named_parameters()) {
      if (!torch::isfinite(p.value()).all().item<bool>()) return net + "." + p.key();
    }
  }
  if (!torch::isfinite(log_alpha_).all().item<bool>()) return "log_alpha";
  return "";
}

namespace {

// Every parameter of `opt` with an Adam state (a fresh one, step 0 and zeros, is what Adam
// itself creates before its first step, so making it early changes nothing).
std::vector<torch::optim::AdamParamState*> AdamStates(torch::optim::Optimizer* opt) {
  std::vector<torch::optim::AdamParamState*> out;
  for (auto& group : opt->param_groups()) {
    SKYSEP_CHECK(!static_cast<torch::optim::AdamOptions&>(group.options()).amsgrad(),
                 "amsgrad states are not saved");
    for (auto& p : group.params()) {
      auto& slot = opt->state()[c10::guts::to_string(p.unsafeGetTensorImpl())];
      if (!slot) {
        auto st = std::make_unique<torch::optim::AdamParamState>();
        st->step(0);
        st->exp_avg(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        st->exp_avg_sq(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        slot = std::move(st);
      }
      out.push_back(static_cast<torch::optim::AdamParamState*>(slot.get()));
    }
  }
  return out;
}

}  // namespace

// The state as named tensors; `counters` gets the int64 tensors that stand for plain counters
// (updates, then each optimiser's steps), which LoadFromString writes back after the copy.
std::vector<nets::NamedTensor> Sac::StateTensors(std::vector<torch::Tensor>* counters) const {
  std::vector<nets::NamedTensor> t;
  for (const auto& [name, mod] : Networks()) nets::AppendModuleTensors(*mod, name, &t);
  t.push_back({"log_alpha", log_alpha_});
  counters->push_back(torch::tensor(updates_, torch::kLong).reshape({}));
  t.push_back({"updates", counters->back()});
  for (const auto& [name, opt] : Optimizers()) {
    const auto states = AdamStates(opt);
    std::vector<int64_t> steps;
    for (const auto* st : states) steps.push_back(st->step());
    counters->push_back(torch::tensor(steps, torch::kLong));
    t.push_back({name + ".step", counters->back()});
    for (size_t i = 0; i < states.size(); ++i) {
      t.push_back({fmt::format("{}.{}.exp_avg", name, i), states[i]->exp_avg()});
      t.push_back({fmt::format("{}.{}.exp_avg_sq", name, i), states[i]->exp_avg_sq()});
    }
  }
  return t;
}

std::vector<std::pair<std::string, torch::optim::Optimizer*>> Sac::Optimizers() const {
  std::vector<std::pair<std::string, torch::optim::Optimizer*>> out = {
      {"actor_opt", actor_opt_.get()},
      {"critic_opt", critic_opt_.get()},
      {"alpha_opt", alpha_opt_.get()}};
  if (value_opt_) out.push_back({"value_opt", value_opt_.get()});
  return out;
}

std::vector<TensorSpec> Sac::StateSpecs() const {
  std::vector<torch::Tensor> counters;
  return nets::SpecsOf(StateTensors(&counters));
}

std::string Sac::SaveToString() const {
  std::vector<torch::Tensor> counters;
  return nets::PackNamedTensors(StateTensors(&counters));
}

void Sac::LoadFromString(std::string_view bytes, const std::string& source) {
  std::vector<torch::Tensor> counters;
  const std::vector<nets::NamedTensor> t = StateTensors(&counters);
  // Counters are checked on the staged values, before anything is copied in.
  const auto check = [&](const std::vector<nets::NamedTensor>& staged) {
    for (const auto& s : staged) {
      if (s.tensor.scalar_type() == torch::kLong && s.tensor.numel() > 0 &&
          (s.tensor.min().item<int64_t>() < 0 ||
           s.tensor.max().item<int64_t>() > (int64_t{1} << 53))) {
        throw Error(ErrorCode::kCorrupt,
                    fmt::format("'{}': counter '{}' out of [0, 2^53]", source, s.name));
      }
    }
  };
  nets::LoadNamedTensors(bytes, t, source, check);
  updates_ = counters[0].item<int64_t>();
  size_t k = 1;
  for (const auto& [name, opt] : Optimizers()) {
    const auto states = AdamStates(opt);
    const auto steps = counters[k++];
    for (size_t i = 0; i < states.size(); ++i) {
      states[i]->step(steps[static_cast<int64_t>(i)].item<int64_t>());
    }
  }
}

std::vector<std::string> Sac::NetworkNames() const {
  std::vector<std::string> out;
  for (const auto& net : Networks()) out.push_back(net.first);
  out.push_back("log_alpha");
  return out;
}

std::vector<torch::Tensor> Sac::AllParameters() const {
  std::vector<torch::Tensor> out;
  for (const auto& net : Networks()) {
    for (const auto& p : net.second->parameters()) out.push_back(p);
  }
  out.push_back(log_alpha_);
  return out;
}

std::vector<int64_t> Sac::Checksums() const {
  torch::NoGradGuard g;
  const auto hash = [](const std::vector<torch::Tensor>& ts) {
    uint64_t h = 0xcbf29ce484222325ULL;
    for (const auto& t : ts) {
      const auto c = t.contiguous();
      h = Fnv1a64(c.data_ptr(), static_cast<size_t>(c.numel()) * c.element_size(), h);
    }
    return static_cast<int64_t>(h);
  };
  std::vector<int64_t> out;
  for (const auto& net : Networks()) out.push_back(hash(net.second->parameters()));
  out.push_back(hash({log_alpha_}));
  return out;
}

}  // namespace skysep::learner
