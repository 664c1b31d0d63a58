#include "common/nets/networks.h"

#include <cmath>
#include <limits>

#include <ATen/autocast_mode.h>

#include "common/error.h"
#include "common/nets/token_attention.h"

namespace skysep::nets {
namespace {

// While alive, LibTorch's CPU autocast is off on this thread (restored at exit): the fp32
// islands inside a LowPrecisionScope.
class AutocastOff {
 public:
  AutocastOff() : was_(at::autocast::is_cpu_enabled()) {
    if (was_) at::autocast::set_cpu_enabled(false);
  }
  ~AutocastOff() {
    if (was_) at::autocast::set_cpu_enabled(true);
  }

 private:
  bool was_;
};

// x w^T + b in fp32 even inside a LowPrecisionScope (bf16 x: one fused kernel that reads it
// directly): the output layers whose values feed the losses, TD targets and log-densities (Q, mu,
// log sigma).
torch::Tensor Fp32Linear(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b) {
  if (x.scalar_type() == torch::kBFloat16) return Fp32HeadOfBf16(x, w, b);
  AutocastOff off;
  return torch::nn::functional::linear(x.to(torch::kFloat), w, b);
}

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

// Each query row's scene (B, N, ...) -> (R, N, ...) and the keys it attends: real aircraft
// other than the query.
torch::Tensor RowsOf(const NetInput& in, const torch::Tensor& per_scene) {
  return per_scene.index_select(0, in.query.select(1, 0));
}

torch::Tensor ValidKeys(const NetInput& in) {
  const auto b = in.query.select(1, 0);
  const auto i = in.query.select(1, 1);
  const auto not_self = torch::arange(in.x.size(1), i.options()).unsqueeze(0) != i.unsqueeze(1);
  return in.mask.index_select(0, b).logical_and(not_self);
}

// The keys each row reads: every aircraft of its scene (index undefined: RowsOf), or the
// `k` nearest valid ones by distance, nearest first (index (R, K) into the scene, K = min(k, N),
// valid false for the padding of rows with fewer); with `self_first` the row's own aircraft,
// then its k - 1 nearest others. From NetInput::nearest when it holds enough (O(k) per row);
// else from every aircraft's distance (O(N) per row, then a partial selection; equal distances
// in topk's order, deterministic for one input).
struct KeySet {
  torch::Tensor index;
  torch::Tensor valid;
};

KeySet SelectKeys(const NetInput& in, const torch::Tensor& valid, int64_t k,
                  bool self_first = false) {
  KeySet out;
  if (k <= 0) {
    out.valid = valid;
    return out;
  }
  const int64_t n = in.x.size(1), kk = std::min<int64_t>(k, n);
  const int64_t others = self_first ? kk - 1 : kk;
  if (in.nearest.defined() && in.nearest.size(1) >= std::min<int64_t>(others, n - 1)) {
    auto idx = in.nearest.slice(1, 0, std::min<int64_t>(others, in.nearest.size(1)));
    if (idx.size(1) < others) {
      idx =
          torch::cat({idx, torch::full({idx.size(0), others - idx.size(1)}, -1, idx.options())}, 1);
    }
    if (self_first) idx = torch::cat({in.query.select(1, 1).unsqueeze(1), idx}, 1);
    out.index = idx.clamp_min(0);
    out.valid = (idx >= 0).logical_and(valid.gather(1, out.index));
    return out;
  }
  const auto own = in.x.index({in.query.select(1, 0), in.query.select(1, 1)}).slice(1, 0, 2);
  const auto d = RowsOf(in, in.x.slice(2, 0, 2)) - own.unsqueeze(1);  // (R, N, 2)
  const auto d2 = (d * d).sum(-1);                                    // (R, N)
  const auto order =
      torch::where(valid, d2, torch::full_like(d2, std::numeric_limits<float>::infinity()));
  out.index = std::get<1>(order.topk(kk, /*dim=*/1, /*largest=*/false, /*sorted=*/true));
  out.valid = valid.gather(1, out.index);
  return out;
}

// per_scene (B, N, C) -> the keys of each row (R, K, C).
torch::Tensor KeyRows(const NetInput& in, const KeySet& keys, const torch::Tensor& per_scene) {
  if (!keys.index.defined()) return RowsOf(in, per_scene);
  const int64_t b = per_scene.size(0), n = per_scene.size(1), c = per_scene.size(2);
  const auto flat = (in.query.select(1, 0).unsqueeze(1) * n + keys.index).reshape({-1});
  return per_scene.reshape({b * n, c}).index_select(0, flat).view({keys.index.size(0), -1, c});
}

// The clean relative transformer's query and pair tokens (also rel-gru's): query = normalised
// (v, sin d, cos d); keys in the query aircraft's frame (x forward, y left): relative position /
// 26,479 m, relative velocity / 50 m/s, f(r). `keys` selects the key aircraft.
void RelPairTokens(const NetInput& in, const KeySet& keys, const torch::Tensor& mean,
                   const torch::Tensor& inv_std, AttentionInputs* out) {
  const auto own = in.x.index({in.query.select(1, 0), in.query.select(1, 1)});  // (R, 8)
  const auto scene = KeyRows(in, keys, in.x.slice(2, 0, 4));                    // (R, K, 4)
  out->query = (own.slice(1, 4, 7) - mean) * inv_std;                           // (R, 3)
  // Forward = (sin psi, cos psi), left = (-cos psi, sin psi).
  const auto st = own.select(1, 7).sin().unsqueeze(1);  // (R, 1)
  const auto ct = own.select(1, 7).cos().unsqueeze(1);
  const auto dx = scene.select(2, 0) - own.select(1, 0).unsqueeze(1);  // (R, K)
  const auto dy = scene.select(2, 1) - own.select(1, 1).unsqueeze(1);
  const auto dvx = scene.select(2, 2) - own.select(1, 2).unsqueeze(1);
  const auto dvy = scene.select(2, 3) - own.select(1, 3).unsqueeze(1);
  const double lu = 1.0 / kRelDistanceUnitM, vu = 1.0 / kRelSpeedUnitMps;
  const auto fwd = (dx * st + dy * ct) * lu;
  const auto left = (dy * st - dx * ct) * lu;
  const auto vfwd = (dvx * st + dvy * ct) * vu;
  const auto vleft = (dvy * st - dvx * ct) * vu;
  const auto r = torch::sqrt(fwd * fwd + left * left);
  const auto f = torch::sigmoid(2.0 - 5.0 * r);
  out->keys = torch::stack({fwd, left, vfwd, vleft, f}, -1);  // (R, K, 5)
  out->valid = keys.valid;
}

// Both transformers: query features and key tokens from Prepare (or `in.prepared`), projected
// query, attention (dot or additive), then [attention heads, query features, action]. The query
// projection reads query + action (critics) or actor_query_dim values (the actor and V: the
// query itself, or AttentionInputs::actor_query when it differs).
class AttentionEncoder : public EncoderImpl {
 public:
  AttentionEncoder(const NetSpec& s, int64_t query_dim, int64_t actor_query_dim, int64_t key_dim,
                   bool with_action)
      : attention_k_(s.attention_k),
        query_dim_(query_dim),
        key_dim_(key_dim),
        with_action_(with_action) {
    const int64_t qin = with_action ? query_dim + kActionDim : actor_query_dim;
    wq_ = register_module(
        "w_q", torch::nn::Linear(torch::nn::LinearOptions(qin, kHeads * key_dim).bias(false)));
    wk_ = register_module(
        "w_k", torch::nn::Linear(torch::nn::LinearOptions(key_dim, kHeads * key_dim).bias(false)));
    wv_ = register_module(
        "w_v", torch::nn::Linear(torch::nn::LinearOptions(key_dim, kHeads * key_dim).bias(false)));
    if (s.attention == pb::LearnerConfig::ADDITIVE) {
      // As a Linear's weight: U(+-1/sqrt(d)).
      const double bound = 1.0 / std::sqrt(static_cast<double>(key_dim));
      v_ = register_parameter("v", torch::empty({kHeads, key_dim}).uniform_(-bound, bound));
    }
  }
  torch::Tensor forward(const NetInput& in, const torch::Tensor& action) override {
    const auto prepared = in.prepared ? in.prepared : Prepare(in);
    const auto& query = prepared->query;
    if (action.defined()) {
      const auto qa = torch::cat({query, action.to(torch::kFloat)}, -1);
      return torch::cat({Attend(qa, *prepared), qa}, -1);
    }
    const auto& qin = prepared->actor_query.defined() ? prepared->actor_query : query;
    return torch::cat({Attend(qin, *prepared), query}, -1);
  }
  int64_t out_dim() const override {
    return kHeads * key_dim_ + query_dim_ + (with_action_ ? kActionDim : 0);
  }

 protected:
  // The abs_tokens statistics as buffers (saved with the weights), and the tokens' first 7
  // values normalised with them: (B, N, 7).
  void RegisterTokenStats(const NetSpec& s) {
    token_mean_ = register_buffer("token_mean", torch::tensor(s.token_mean));
    token_inv_std_ = register_buffer("token_inv_std", 1.0 / torch::tensor(s.token_std));
  }
  torch::Tensor NormalisedTokens(const NetInput& in) const {
    return (in.x.slice(2, 0, 7) - token_mean_) * token_inv_std_;
  }
  int64_t attention_k_;

 private:
  torch::Tensor Attend(const torch::Tensor& qin, const AttentionInputs& in) {
    if (v_.defined()) return AdditiveAttention(qin, wq_->weight, wk_->weight, wv_->weight, v_, in);
    return Attention(qin, wq_->weight, wk_->weight, wv_->weight, in);
  }
  torch::Tensor token_mean_, token_inv_std_;
  int64_t query_dim_, key_dim_;
  bool with_action_;
  torch::nn::Linear wq_{nullptr}, wk_{nullptr}, wv_{nullptr};
  torch::Tensor v_;  // additive attention only
};

// Query: the ownship's 7 normalised values; keys: the other aircraft's normalised (x, y, vx, vy).
// atcenv: the actor's and V's query projects only the ownship's normalised (x, y, vx, vy), and
// the keys include the ownship.
class AbsAttentionEncoder : public AttentionEncoder {
 public:
  AbsAttentionEncoder(const NetSpec& s, bool with_action)
      : AttentionEncoder(s, 7, s.networks == pb::LearnerConfig::ATCENV ? 4 : 7, 4, with_action),
        atcenv_(s.networks == pb::LearnerConfig::ATCENV) {
    RegisterTokenStats(s);
  }
  std::shared_ptr<const AttentionInputs> Prepare(const NetInput& in) const override {
    SKYSEP_CHECK(in.query.defined() && in.mask.defined(), "transformer input needs query and mask");
    torch::NoGradGuard g;
    auto out = std::make_shared<AttentionInputs>();
    const auto norm = NormalisedTokens(in);                                   // (B, N, 7)
    out->query = norm.index({in.query.select(1, 0), in.query.select(1, 1)});  // (R, 7)
    if (atcenv_) {
      // The aircraft itself is a key (at distance 0: first), then its k nearest others.
      const KeySet keys = SelectKeys(in, in.mask.index_select(0, in.query.select(1, 0)),
                                     attention_k_ > 0 ? attention_k_ + 1 : 0, /*self_first=*/true);
      out->keys = KeyRows(in, keys, norm.slice(2, 0, 4));  // (R, K, 4)
      out->actor_query = out->query.slice(1, 0, 4);
      out->valid = keys.valid;
    } else {
      const KeySet keys = SelectKeys(in, ValidKeys(in), attention_k_);
      out->keys = KeyRows(in, keys, norm.slice(2, 0, 4));  // (R, K, 4)
      out->valid = keys.valid;
    }
    return out;
  }

 private:
  bool atcenv_;
};

// Query: normalised (v, sin d, cos d). Keys: pair tokens (RelPairTokens).
class RelAttentionEncoder : public AttentionEncoder {
 public:
  RelAttentionEncoder(const NetSpec& s, bool with_action)
      : AttentionEncoder(s, 3, 3, 5, with_action) {
    // Normalised with the abs_tokens statistics of those columns.
    mean_ = register_buffer("query_mean", torch::tensor(s.token_mean).slice(0, 4, 7).clone());
    inv_std_ =
        register_buffer("query_inv_std", (1.0 / torch::tensor(s.token_std)).slice(0, 4, 7).clone());
  }
  std::shared_ptr<const AttentionInputs> Prepare(const NetInput& in) const override {
    SKYSEP_CHECK(in.query.defined() && in.mask.defined(), "transformer input needs query and mask");
    torch::NoGradGuard g;
    auto out = std::make_shared<AttentionInputs>();
    RelPairTokens(in, SelectKeys(in, ValidKeys(in), attention_k_), mean_, inv_std_, out.get());
    return out;
  }

 private:
  torch::Tensor mean_, inv_std_;
};

// rel-gru: the pair tokens of the k (or all) nearest other aircraft, farthest first, through a
// GRU cell one aircraft at a time (a row's state passes its invalid keys unchanged), then
// [final state, query (3), action].
class GruEncoder : public EncoderImpl {
 public:
  GruEncoder(const NetSpec& s, bool with_action)
      : attention_k_(s.attention_k), with_action_(with_action) {
    mean_ = register_buffer("query_mean", torch::tensor(s.token_mean).slice(0, 4, 7).clone());
    inv_std_ =
        register_buffer("query_inv_std", (1.0 / torch::tensor(s.token_std)).slice(0, 4, 7).clone());
    cell_ = register_module("gru", torch::nn::GRUCell(torch::nn::GRUCellOptions(5, kGruHidden)));
  }
  std::shared_ptr<const AttentionInputs> Prepare(const NetInput& in) const override {
    SKYSEP_CHECK(in.query.defined() && in.mask.defined(), "rel-gru input needs query and mask");
    torch::NoGradGuard g;
    auto out = std::make_shared<AttentionInputs>();
    KeySet keys = SelectKeys(in, ValidKeys(in), attention_k_ > 0 ? attention_k_ : in.x.size(1));
    keys.index = keys.index.flip(1);  // nearest last; invalid padding first
    keys.valid = keys.valid.flip(1);
    RelPairTokens(in, keys, mean_, inv_std_, out.get());
    return out;
  }
  torch::Tensor forward(const NetInput& in, const torch::Tensor& action) override {
    const auto prepared = in.prepared ? in.prepared : Prepare(in);
    AutocastOff off;
    const auto& x = prepared->keys;                   // (R, K, 5)
    const auto valid = prepared->valid.unsqueeze(2);  // (R, K, 1)
    auto h = torch::zeros({x.size(0), kGruHidden}, x.options());
    for (int64_t t = 0; t < x.size(1); ++t) {
      h = torch::where(valid.select(1, t), cell_->forward(x.select(1, t), h), h);
    }
    if (action.defined()) return torch::cat({h, prepared->query, action.to(torch::kFloat)}, -1);
    return torch::cat({h, prepared->query}, -1);
  }
  int64_t out_dim() const override { return kGruHidden + 3 + (with_action_ ? kActionDim : 0); }

 private:
  int64_t attention_k_;
  bool with_action_;
  torch::Tensor mean_, inv_std_;
  torch::nn::GRUCell cell_{nullptr};
};

// The published code's OwnRef transformer (spec 8.2-8.3): query = [7 normalised values, raw
// psi_i]; pair tokens from differences of normalised (x, y, vx, vy) rotated counter-clockwise by
// theta = pi/2 - psi_j, key = [x'/r, y'/r, dvx', dvy', sigmoid(2 - 5 r)].
class AtcenvRelAttentionEncoder : public AttentionEncoder {
 public:
  AtcenvRelAttentionEncoder(const NetSpec& s, bool with_action)
      : AttentionEncoder(s, 8, 8, 5, with_action) {
    RegisterTokenStats(s);
  }
  std::shared_ptr<const AttentionInputs> Prepare(const NetInput& in) const override {
    SKYSEP_CHECK(in.query.defined() && in.mask.defined(), "transformer input needs query and mask");
    torch::NoGradGuard g;
    auto out = std::make_shared<AttentionInputs>();
    const auto b = in.query.select(1, 0), i = in.query.select(1, 1);
    const auto token = torch::cat({NormalisedTokens(in), in.x.slice(2, 7, 8)}, -1);  // (B, N, 8)
    out->query = token.index({b, i});                                                // (R, 8)
    const KeySet keys = SelectKeys(in, ValidKeys(in), attention_k_);
    const auto scene = KeyRows(in, keys, token);  // (R, K, 8)
    const auto delta = scene.slice(2, 0, 4) - out->query.slice(1, 0, 4).unsqueeze(1);
    const auto theta = M_PI / 2 - scene.select(2, 7);  // (R, N)
    const auto c = theta.cos(), sn = theta.sin();
    const auto rotate = [&](int64_t k, torch::Tensor* u, torch::Tensor* v) {
      const auto p = delta.select(2, k), q = delta.select(2, k + 1);
      *u = p * c - q * sn;
      *v = p * sn + q * c;
    };
    torch::Tensor x, y, vx, vy;
    rotate(0, &x, &y);
    rotate(2, &vx, &vy);
    const auto r = torch::sqrt(x * x + y * y);
    // The published code divides by r unguarded; r = 0 only for coincident aircraft (and
    // padding, which is masked), where the direction is taken as 0.
    const auto inv_r = torch::where(r > 0, 1.0 / r.clamp_min(1e-12), torch::zeros_like(r));
    out->keys = torch::stack({x * inv_r, y * inv_r, vx, vy, torch::sigmoid(2.0 - 5.0 * r)}, -1);
    out->valid = keys.valid;
    return out;
  }
};

// A row's masked softmax weights over its keys: score (R, M, H) -> weights (R, M, H), 0 at
// invalid keys and for rows with none.
torch::Tensor MaskedSoftmax(const torch::Tensor& score, const torch::Tensor& valid, int64_t dim) {
  const auto v = valid.to(score.scalar_type());
  // A finite fill: a row with no valid key softmaxes to uniform (no NaN forward or backward),
  // then is zeroed.
  return torch::softmax(score.masked_fill(valid.logical_not(), -1e30), dim) * v;
}

// out_h = Wv_h xbar_h for every head as one block-diagonal product: xbar (R, H, e) -> (R, H d).
torch::Tensor ValueProjection(const torch::Tensor& xbar, const torch::Tensor& w_v) {
  const int64_t d = w_v.size(0) / kHeads;
  std::vector<torch::Tensor> blocks;
  for (int64_t h = 0; h < kHeads; ++h) blocks.push_back(w_v.slice(0, h * d, (h + 1) * d));
  return torch::matmul(xbar.reshape({xbar.size(0), -1}), torch::block_diag(blocks).t());
}

void UniformInit(torch::nn::Linear& l, double bound) {
  torch::NoGradGuard g;
  l->weight.uniform_(-bound, bound);
  l->bias.uniform_(-bound, bound);
}

}  // namespace

// q_h . (Wk_h x_m) = (Wk_h^T q_h) . x_m and sum_m w_hm Wv_h x_m = Wv_h (sum_m w_hm x_m).
torch::Tensor Attention(const torch::Tensor& qin, const torch::Tensor& w_q,
                        const torch::Tensor& w_k, const torch::Tensor& w_v,
                        const AttentionInputs& in) {
  AutocastOff off;
  const int64_t e = in.keys.size(2), d = w_k.size(0) / kHeads;
  // W_qk[h e, q_in] = Wk_h^T Wq_h: the queries projected straight into key-token space.
  const auto w_qk = torch::bmm(w_k.view({kHeads, d, e}).transpose(1, 2), w_q.view({kHeads, d, -1}))
                        .reshape({kHeads * e, -1});
  const auto qk = torch::matmul(qin.to(torch::kFloat), w_qk.t()).view({-1, kHeads, e});
  const double scale = 1.0 / std::sqrt(static_cast<double>(d));
  torch::Tensor xbar;
  if (in.keys.size(1) <= kTokenAttentionMaxKeys) {
    xbar = TokenAttention(qk, in.keys, in.valid, scale);
  } else {
    const auto score = torch::bmm(in.keys, qk.transpose(1, 2)) * scale;  // (R, M, H)
    const auto w = MaskedSoftmax(score, in.valid.unsqueeze(2), 1);
    xbar = torch::bmm(w.transpose(1, 2), in.keys);  // (R, H, e)
  }
  return ValueProjection(xbar, w_v);
}

torch::Tensor AdditiveAttention(const torch::Tensor& qin, const torch::Tensor& w_q,
                                const torch::Tensor& w_k, const torch::Tensor& w_v,
                                const torch::Tensor& v, const AttentionInputs& in) {
  AutocastOff off;
  const int64_t r = in.keys.size(0), m = in.keys.size(1), d = w_k.size(0) / kHeads;
  const auto qp = torch::matmul(qin.to(torch::kFloat), w_q.t()).view({r, 1, kHeads, d});
  const auto kp = torch::matmul(in.keys, w_k.t()).view({r, m, kHeads, d});
  const auto score = (torch::tanh(qp + kp) * v.view({1, 1, kHeads, d})).sum(-1);  // (R, M, H)
  const auto w = MaskedSoftmax(score, in.valid.unsqueeze(2), 1);
  return ValueProjection(torch::bmm(w.transpose(1, 2), in.keys), w_v);
}

std::string DescribeSpec(const NetSpec& s) {
  std::string d = "architecture=" + std::string(ArchitectureName(s.architecture)) +
                  " obs_dim=" + std::to_string(s.obs_dim) + " hidden=" + std::to_string(s.hidden);
  if (s.networks != pb::LearnerConfig::CLEAN)
    d += std::string(" networks=") + NetworksName(s.networks);
  if (s.attention == pb::LearnerConfig::ADDITIVE) d += " attention=additive";
  return d;
}

const char* NetworksName(pb::LearnerConfig::Networks n) {
  return n == pb::LearnerConfig::ATCENV ? "atcenv" : "clean";
}

bool IsTransformer(pb::Architecture a) {
  return a == pb::ABS_TRANSFORMER || a == pb::REL_TRANSFORMER;
}

bool ReadsTokens(pb::Architecture a) { return IsTransformer(a) || a == pb::REL_GRU; }

const char* ArchitectureName(pb::Architecture a) {
  switch (a) {
    case pb::ABS_FNN:
      return "abs-fnn";
    case pb::REL_FNN:
      return "rel-fnn";
    case pb::ABS_TRANSFORMER:
      return "abs-transformer";
    case pb::REL_TRANSFORMER:
      return "rel-transformer";
    case pb::REL_GRU:
      return "rel-gru";
  }
  return "unknown";
}

std::shared_ptr<EncoderImpl> MakeEncoder(const NetSpec& spec, bool with_action) {
  switch (spec.architecture) {
    case pb::ABS_TRANSFORMER:
      return std::make_shared<AbsAttentionEncoder>(spec, with_action);
    case pb::REL_TRANSFORMER:
      if (spec.networks == pb::LearnerConfig::ATCENV) {
        return std::make_shared<AtcenvRelAttentionEncoder>(spec, with_action);
      }
      return std::make_shared<RelAttentionEncoder>(spec, with_action);
    case pb::REL_GRU:
      return std::make_shared<GruEncoder>(spec, with_action);
    default:
      return std::make_shared<FnnEncoder>(spec.obs_dim, with_action);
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

ActorImpl::Output ActorImpl::forward(const NetInput& in, bool deterministic,
                                     const torch::Tensor& noise) {
  auto h = torch::relu(fc1_->forward(encoder_->forward(in, torch::Tensor())));
  h = torch::relu(fc2_->forward(h));
  // Both heads as one fp32 product: one pass over h.
  const auto heads = Fp32Linear(h, torch::cat({mu_->weight, log_std_->weight}),
                                torch::cat({mu_->bias, log_std_->bias}));
  const auto mu = torch::tanh(heads.slice(1, 0, kActionDim));
  const auto log_std = -20.0 + 11.0 * (torch::tanh(heads.slice(1, kActionDim)) + 1.0);
  Output out;
  out.mean = torch::tanh(mu);
  if (deterministic) {
    out.action = out.mean;
    out.log_prob = TanhGaussianLogProb(mu, mu, log_std);
    return out;
  }
  const auto z = mu + torch::exp(log_std) * (noise.defined() ? noise : torch::randn_like(mu));
  out.action = torch::tanh(z);
  out.log_prob = TanhGaussianLogProb(z, mu, log_std);
  return out;
}

NetInput ActorImpl::Prepare(const NetInput& in) const {
  NetInput out = in;
  if (!out.prepared) out.prepared = encoder_->Prepare(in);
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
  return Fp32Linear(h, out_->weight, out_->bias);
}

ValueImpl::ValueImpl(const NetSpec& spec) {
  encoder_ = register_module("encoder", MakeEncoder(spec, false));
  fc1_ = register_module("fc1", torch::nn::Linear(encoder_->out_dim(), spec.hidden));
  fc2_ = register_module("fc2", torch::nn::Linear(spec.hidden, spec.hidden));
  out_ = register_module("out", torch::nn::Linear(spec.hidden, 1));
  UniformInit(out_, 3e-3);
}

torch::Tensor ValueImpl::forward(const NetInput& in) {
  auto h = torch::relu(fc1_->forward(encoder_->forward(in, torch::Tensor())));
  h = torch::relu(fc2_->forward(h));
  return Fp32Linear(h, out_->weight, out_->bias);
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
