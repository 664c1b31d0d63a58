#include "common/nets/networks.h"

#include <cmath>

#include "common/error.h"

namespace skysep::nets {
namespace {

// softmax over keys with invalid keys masked; a row with no valid key attends to nothing (0).
torch::Tensor MaskedAttention(const torch::Tensor& q,   // (R, h, d)
                              const torch::Tensor& k,   // (R, M, h, d)
                              const torch::Tensor& v,   // (R, M, h, d)
                              const torch::Tensor& valid) {  // (R, M) bool
  const double scale = 1.0 / std::sqrt(static_cast<double>(q.size(2)));
  auto scores = torch::einsum("rhd,rmhd->rhm", {q, k}) * scale;  // (R, h, M)
  const auto valid_h = valid.unsqueeze(1);                        // (R, 1, M)
  scores = scores.masked_fill(valid_h.logical_not(), -1e30);
  auto w = torch::softmax(scores, -1) * valid_h.to(scores.dtype());
  auto out = torch::einsum("rhm,rmhd->rhd", {w, v});              // (R, h, d)
  return out.reshape({q.size(0), -1});
}

torch::Tensor Linear(torch::nn::Linear& l, const torch::Tensor& x) { return l->forward(x); }

class FnnEncoder : public EncoderImpl {
 public:
  FnnEncoder(int64_t obs_dim, bool with_action) : dim_(obs_dim + (with_action ? kActionDim : 0)) {}
  torch::Tensor forward(const NetInput& in, const torch::Tensor& action) override {
    return action.defined() ? torch::cat({in.x, action}, -1) : in.x;
  }
  int64_t out_dim() const override { return dim_; }

 private:
  int64_t dim_;
};

// Shared by both transformers: gathers each query row's scene and ownship token.
struct Gathered {
  torch::Tensor own;    // (R, 8) raw ownship token
  torch::Tensor scene;  // (R, N, 8) raw tokens of the query's scene
  torch::Tensor valid;  // (R, N) keys to attend: real aircraft other than the query
};

Gathered Gather(const NetInput& in) {
  SKYSEP_CHECK(in.query.defined() && in.mask.defined(), "transformer input needs query and mask");
  const auto b = in.query.select(1, 0);
  const auto i = in.query.select(1, 1);
  Gathered g;
  g.scene = in.x.index_select(0, b);                                   // (R, N, 8)
  g.own = in.x.index({b, i});                                          // (R, 8)
  const auto n = in.x.size(1);
  const auto not_self = torch::arange(n, i.options()).unsqueeze(0) != i.unsqueeze(1);
  g.valid = in.mask.index_select(0, b).logical_and(not_self);
  return g;
}

class AbsAttentionEncoder : public EncoderImpl {
 public:
  AbsAttentionEncoder(const NetSpec& s, bool with_action) : with_action_(with_action) {
    mean_ = register_buffer("token_mean", torch::tensor(s.token_mean));
    inv_std_ = register_buffer("token_inv_std", 1.0 / torch::tensor(s.token_std));
    const int64_t qin = 7 + (with_action ? kActionDim : 0);
    wq_ = register_module("w_q", torch::nn::Linear(torch::nn::LinearOptions(qin, kHeads * 4).bias(false)));
    wk_ = register_module("w_k", torch::nn::Linear(torch::nn::LinearOptions(4, kHeads * 4).bias(false)));
    wv_ = register_module("w_v", torch::nn::Linear(torch::nn::LinearOptions(4, kHeads * 4).bias(false)));
  }
  torch::Tensor forward(const NetInput& in, const torch::Tensor& action) override {
    const Gathered g = Gather(in);
    const auto own = (g.own.slice(1, 0, 7) - mean_) * inv_std_;               // (R, 7)
    const auto kv = (g.scene.slice(2, 0, 4) - mean_.slice(0, 0, 4)) * inv_std_.slice(0, 0, 4);
    const auto qin = action.defined() ? torch::cat({own, action}, -1) : own;
    const int64_t r = own.size(0), n = kv.size(1);
    const auto q = Linear(wq_, qin).view({r, kHeads, 4});
    const auto k = Linear(wk_, kv.reshape({r * n, 4})).view({r, n, kHeads, 4});
    const auto v = Linear(wv_, kv.reshape({r * n, 4})).view({r, n, kHeads, 4});
    const auto att = MaskedAttention(q, k, v, g.valid);                         // (R, 12)
    return action.defined() ? torch::cat({att, own, action}, -1) : torch::cat({att, own}, -1);
  }
  int64_t out_dim() const override { return kHeads * 4 + 7 + (with_action_ ? kActionDim : 0); }

 private:
  bool with_action_;
  torch::Tensor mean_, inv_std_;
  torch::nn::Linear wq_{nullptr}, wk_{nullptr}, wv_{nullptr};
};

class RelAttentionEncoder : public EncoderImpl {
 public:
  RelAttentionEncoder(const NetSpec& s, bool with_action) : with_action_(with_action) {
    // Query = (v, sin d, cos d), normalised with the abs_tokens statistics of those columns.
    mean_ = register_buffer("query_mean", torch::tensor(s.token_mean).slice(0, 4, 7).clone());
    inv_std_ = register_buffer("query_inv_std",
                               (1.0 / torch::tensor(s.token_std)).slice(0, 4, 7).clone());
    const int64_t qin = 3 + (with_action ? kActionDim : 0);
    wq_ = register_module("w_q", torch::nn::Linear(torch::nn::LinearOptions(qin, kHeads * 5).bias(false)));
    wk_ = register_module("w_k", torch::nn::Linear(torch::nn::LinearOptions(5, kHeads * 5).bias(false)));
    wv_ = register_module("w_v", torch::nn::Linear(torch::nn::LinearOptions(5, kHeads * 5).bias(false)));
  }
  torch::Tensor forward(const NetInput& in, const torch::Tensor& action) override {
    const Gathered g = Gather(in);
    const auto own = (g.own.slice(1, 4, 7) - mean_) * inv_std_;                  // (R, 3)
    const auto qin = action.defined() ? torch::cat({own, action}, -1) : own;
    // Pair tokens in the query's frame: forward = (sin psi, cos psi), left = (-cos, sin).
    const auto st = g.own.select(1, 7).sin().unsqueeze(1);                  // (R, 1)
    const auto ct = g.own.select(1, 7).cos().unsqueeze(1);
    const auto dx = g.scene.select(2, 0) - g.own.select(1, 0).unsqueeze(1);     // (R, N)
    const auto dy = g.scene.select(2, 1) - g.own.select(1, 1).unsqueeze(1);
    const auto dvx = g.scene.select(2, 2) - g.own.select(1, 2).unsqueeze(1);
    const auto dvy = g.scene.select(2, 3) - g.own.select(1, 3).unsqueeze(1);
    const double lu = 1.0 / kRelDistanceUnitM, vu = 1.0 / kRelSpeedUnitMps;
    const auto fwd = (dx * st + dy * ct) * lu;
    const auto left = (dy * st - dx * ct) * lu;
    const auto vfwd = (dvx * st + dvy * ct) * vu;
    const auto vleft = (dvy * st - dvx * ct) * vu;
    const auto r = torch::sqrt(fwd * fwd + left * left);
    const auto f = torch::sigmoid(2.0 - 5.0 * r);
    const auto kv = torch::stack({fwd, left, vfwd, vleft, f}, -1);               // (R, N, 5)
    const int64_t rows = own.size(0), n = kv.size(1);
    const auto flat = kv.reshape({rows * n, 5});
    const auto q = Linear(wq_, qin).view({rows, kHeads, 5});
    const auto k = Linear(wk_, flat).view({rows, n, kHeads, 5});
    const auto v = Linear(wv_, flat).view({rows, n, kHeads, 5});
    const auto att = MaskedAttention(q, k, v, g.valid);                          // (R, 15)
    return action.defined() ? torch::cat({att, own, action}, -1) : torch::cat({att, own}, -1);
  }
  int64_t out_dim() const override { return kHeads * 5 + 3 + (with_action_ ? kActionDim : 0); }

 private:
  bool with_action_;
  torch::Tensor mean_, inv_std_;
  torch::nn::Linear wq_{nullptr}, wk_{nullptr}, wv_{nullptr};
};

void UniformInit(torch::nn::Linear& l, double bound) {
  torch::NoGradGuard g;
  l->weight.uniform_(-bound, bound);
  l->bias.uniform_(-bound, bound);
}

}  // namespace

std::string DescribeSpec(const NetSpec& s) {
  return "architecture=" + std::string(ArchitectureName(s.architecture)) +
         " obs_dim=" + std::to_string(s.obs_dim) + " hidden=" + std::to_string(s.hidden);
}

bool IsTransformer(pb::Architecture a) {
  return a == pb::ABS_TRANSFORMER || a == pb::REL_TRANSFORMER;
}

const char* ArchitectureName(pb::Architecture a) {
  switch (a) {
    case pb::ABS_FNN: return "abs-fnn";
    case pb::REL_FNN: return "rel-fnn";
    case pb::ABS_TRANSFORMER: return "abs-transformer";
    case pb::REL_TRANSFORMER: return "rel-transformer";
  }
  return "unknown";
}

std::shared_ptr<EncoderImpl> MakeEncoder(const NetSpec& spec, bool with_action) {
  switch (spec.architecture) {
    case pb::ABS_TRANSFORMER: return std::make_shared<AbsAttentionEncoder>(spec, with_action);
    case pb::REL_TRANSFORMER: return std::make_shared<RelAttentionEncoder>(spec, with_action);
    default: return std::make_shared<FnnEncoder>(spec.obs_dim, with_action);
  }
}

ActorImpl::ActorImpl(const NetSpec& spec) : spec_(spec) {
  encoder_ = register_module("encoder", MakeEncoder(spec, false));
  fc1_ = register_module("fc1", torch::nn::Linear(encoder_->out_dim(), spec.hidden));
  fc2_ = register_module("fc2", torch::nn::Linear(spec.hidden, spec.hidden));
  mu_ = register_module("mu", torch::nn::Linear(spec.hidden, kActionDim));
  log_std_ = register_module("log_std", torch::nn::Linear(spec.hidden, kActionDim));
  UniformInit(mu_, 3e-3);
  UniformInit(log_std_, 3e-3);
}

ActorImpl::Output ActorImpl::forward(const NetInput& in, bool deterministic) {
  auto h = torch::relu(fc1_->forward(encoder_->forward(in, torch::Tensor())));
  h = torch::relu(fc2_->forward(h));
  const auto mu = torch::tanh(mu_->forward(h));
  const auto log_std = -20.0 + 11.0 * (torch::tanh(log_std_->forward(h)) + 1.0);
  Output out;
  out.mean = torch::tanh(mu);
  if (deterministic) {
    out.action = out.mean;
    out.log_prob = TanhGaussianLogProb(mu, mu, log_std);
    return out;
  }
  const auto z = mu + torch::exp(log_std) * torch::randn_like(mu);
  out.action = torch::tanh(z);
  out.log_prob = TanhGaussianLogProb(z, mu, log_std);
  return out;
}

CriticImpl::CriticImpl(const NetSpec& spec) {
  encoder_ = register_module("encoder", MakeEncoder(spec, true));
  fc1_ = register_module("fc1", torch::nn::Linear(encoder_->out_dim(), spec.hidden));
  fc2_ = register_module("fc2", torch::nn::Linear(spec.hidden, spec.hidden));
  out_ = register_module("out", torch::nn::Linear(spec.hidden, 1));
  UniformInit(out_, 3e-3);
}

torch::Tensor CriticImpl::forward(const NetInput& in, const torch::Tensor& action) {
  auto h = torch::relu(fc1_->forward(encoder_->forward(in, action)));
  h = torch::relu(fc2_->forward(h));
  return out_->forward(h);
}

torch::Tensor TanhGaussianLogProb(const torch::Tensor& z, const torch::Tensor& mu,
                                  const torch::Tensor& log_std) {
  static const double kLogSqrt2Pi = 0.5 * std::log(2.0 * M_PI);
  const auto normal = -0.5 * ((z - mu) * torch::exp(-log_std)).pow(2) - log_std - kLogSqrt2Pi;
  // log(1 - tanh(z)^2) = 2 (log 2 - z - softplus(-2 z)), stable for large |z|.
  const auto log_det = 2.0 * (std::log(2.0) - z - torch::softplus(-2.0 * z));
  return (normal - log_det).sum(-1, /*keepdim=*/true);
}

int64_t ParameterBytes(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel() * static_cast<int64_t>(p.element_size());
  return n;
}

}  // namespace skysep::nets
