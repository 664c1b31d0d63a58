// The four policy architectures of the paper as SAC actors and critics (LibTorch).
//
// Inputs (NetInput): FNNs take normalised observation rows; transformers take the raw
// per-aircraft tokens of every scene [x, y, vx, vy, v, sin d, cos d, track] (m, m/s, rad)
// with a padding mask, plus the (scene, aircraft) pair of each output row, and normalise
// inside (their statistics are buffers, saved with the weights).
//
// 1. ABS_FNN / 2. REL_FNN: obs -> 256 -> ReLU -> 256 -> ReLU -> heads.
// 3. ABS_TRANSFORMER: one block of scaled dot-product attention (the key and value projections
//    applied on the query side, the same function: networks.cc, Attention), h = 3 heads, bias-free
//    projections, query from the ownship's 7 normalised values (d_q = 7), keys and values from
//    the other aircraft's normalised (x, y, vx, vy) (d_k = d_v = 4), no output projection;
//    heads (12) concatenated with the ownship's 7 values = 19 into the MLP.
// 4. REL_TRANSFORMER: keys and values are pair tokens in the query aircraft's own frame
//    (x forward, y left): relative position / 26,479 m, relative velocity / 50 m/s, and the
//    distance map f(r) = 1 / (1 + exp(-1 + 5 (r - 0.2))), r = distance / 26,479 m (eq. 5 in
//    its logistic form); d_k = d_v = 5; query = normalised [v, sin d, cos d] (d_q = 3); h = 3;
//    15 + 3 = 18 into the MLP. The (R, N, 5) pair tokens are built per query row, the paper's
//    factor N - 1 in attention work.
// Critics Q(s, a) append the action to the query (transformers) or the observation (FNNs)
// and to the MLP input. Attention masks padding and (but for 3') the query aircraft itself.
//
// NetSpec::networks = ATCENV (learner.networks = atcenv) computes as the published code
// (spec sections 8, 10 items 7-11; tokens normalised with the abs_tokens statistics):
// 3'. ABS_TRANSFORMER: the actor's and V's query projects only the normalised (x, y, vx, vy)
//    (4 -> 12); Q's the 7 values and the action (9 -> 12); the keys include the query aircraft
//    itself; heads 12 + the 7 values (+ action) into the MLP, as in 3.
// 4'. REL_TRANSFORMER: query = the full 8-value token (7 normalised values and the raw track
//    psi_i); pair tokens from differences of normalised (x, y, vx, vy), both pairs rotated
//    counter-clockwise by pi/2 - psi_j (the KEY's track: not rotation-invariant), r the
//    rotated position's length in normalised units, key = [x'/r, y'/r, dvx', dvy',
//    1 / (1 + exp(-1 + 5 (r - 0.2)))]; 15 + 8 (+ action) into the MLP.
// FNNs are the same in both sets.
//
// The variants of the paper's discussion (docs/learner.md):
// - NetSpec::attention = ADDITIVE (clean networks): both transformers score a key x_m by
//   v_h^T tanh(W_q,h q + W_k,h x_m) (per head, no scaling) instead of a dot product; v (h, d) is
//   the only extra weight.
// - NetSpec::attention_k = k > 0 (both sets): the transformers (and rel-gru) read only the k
//   nearest other aircraft (the atcenv absolute transformer: itself and its k nearest); an
//   inference setting, not a weight.
// 5. REL_GRU: a GRU (kGruHidden) over the relative transformer's pair tokens, the other
//    aircraft sorted by distance, farthest first and nearest last; its final state and the
//    query's 3 values (+ action) into the MLP.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "common/nets/architecture.h"
#include "proto/config.pb.h"

namespace skysep::nets {

// What a transformer's encoder reads of an input before any weight touches it: the same for
// every network of one NetSpec, so computed once per input (ActorImpl::Prepare) and shared.
struct AttentionInputs {
  torch::Tensor query;  // (R, d_q) normalised query features of each row's ownship
  // What the actor's and V's query projection reads when it is not `query` (atcenv absolute
  // transformer: its first 4 values); undefined otherwise. Critics always project query + action.
  torch::Tensor actor_query;
  torch::Tensor keys;   // (R, N, e) key/value tokens, before projection
  torch::Tensor valid;  // (R, N) bool: keys to attend (real aircraft other than the query;
                        // atcenv absolute transformer: the query aircraft too)
  // With NetSpec::attention_k = k (and always for rel-gru) keys and valid hold K = min(k, N)
  // (rel-gru: k or N) keys per row instead of N, sorted by distance, nearest first (rel-gru:
  // nearest last); rows with fewer real neighbours end (rel-gru: begin) with invalid keys.
};

struct NetInput {
  torch::Tensor x;      // FNN: (R, D). Transformer: (B, N, kTokenDim) raw tokens.
  torch::Tensor mask;   // Transformer: (B, N) bool, true for a real aircraft.
  torch::Tensor query;  // Transformer: (R, 2) int64, (scene, aircraft) of each output row.
  // Transformer: set by Prepare with the same NetSpec; computed on the fly when null.
  std::shared_ptr<const AttentionInputs> prepared;
  // Transformer, optional: each row's other aircraft, nearest first, (R, M) int64, -1 padding
  // (Featurizer::set_nearest_keys, from the simulator's pair index). With it the k nearest keys
  // of NetSpec::attention_k (k <= M) are read from here, O(k) per row, instead of from every
  // aircraft's distance (the same keys but where distances tie within float rounding).
  torch::Tensor nearest;
  int64_t rows() const { return query.defined() ? query.size(0) : x.size(0); }
};

// Maps an input (and, for critics, actions (R, 2)) to feature rows (R, out_dim()).
class EncoderImpl : public torch::nn::Module {
 public:
  virtual torch::Tensor forward(const NetInput& in, const torch::Tensor& action) = 0;
  virtual int64_t out_dim() const = 0;
  // Transformers: the weight-free part of forward (null for FNNs).
  virtual std::shared_ptr<const AttentionInputs> Prepare(const NetInput&) const { return nullptr; }
};

// Builds the encoder of `spec`; with_action for critics.
std::shared_ptr<EncoderImpl> MakeEncoder(const NetSpec& spec, bool with_action);

// Squashed-Gaussian policy. Heads as the published code: mu = tanh(mu_layer(h)),
// log sigma = -20 + 11 (tanh(log_std_layer(h)) + 1) in (-20, 2), both initialised U(+-3e-3).
class ActorImpl : public torch::nn::Module {
 public:
  explicit ActorImpl(const NetSpec& spec);
  struct Output {
    torch::Tensor action;    // (R, 2) in (-1, 1)
    torch::Tensor log_prob;  // (R, 1)
    torch::Tensor mean;      // (R, 2) tanh(mu): the deterministic action
  };
  // Samples with the reparameterisation trick (deterministic: action = tanh(mu)).
  // `noise`: the standard normal draws (R, 2) of a stochastic action; drawn from the torch
  // generator when undefined.
  Output forward(const NetInput& in, bool deterministic = false,
                 const torch::Tensor& noise = torch::Tensor());
  // `in` with its AttentionInputs computed, for an input that several networks of this NetSpec
  // read (the learner's update); `in` itself for FNNs.
  NetInput Prepare(const NetInput& in) const;
  const NetSpec& spec() const { return spec_; }

 private:
  NetSpec spec_;
  std::shared_ptr<EncoderImpl> encoder_;
  torch::nn::Linear fc1_{nullptr}, fc2_{nullptr}, mu_{nullptr}, log_std_{nullptr};
};
TORCH_MODULE(Actor);

class CriticImpl : public torch::nn::Module {
 public:
  explicit CriticImpl(const NetSpec& spec);
  torch::Tensor forward(const NetInput& in, const torch::Tensor& action);  // (R, 1)

 private:
  std::shared_ptr<EncoderImpl> encoder_;
  torch::nn::Linear fc1_{nullptr}, fc2_{nullptr}, out_{nullptr};
};
TORCH_MODULE(Critic);

// The state value V(s) of the published code's SAC (learner.algorithm = sac_value): the
// actor's encoder and MLP with one output, initialised like the critics' output.
class ValueImpl : public torch::nn::Module {
 public:
  explicit ValueImpl(const NetSpec& spec);
  torch::Tensor forward(const NetInput& in);  // (R, 1)

 private:
  std::shared_ptr<EncoderImpl> encoder_;
  torch::nn::Linear fc1_{nullptr}, fc2_{nullptr}, out_{nullptr};
};
TORCH_MODULE(Value);

// Scaled dot-product attention with queries W_q qin (R, h d) over in.keys (R, M, e), key and
// value projections w_k, w_v (h d, e): the same function as projecting every key token, computed
// with the projections moved to the query side (W_qk = Wk_h^T Wq_h per head) and one fused
// softmax kernel over the raw tokens (token_attention.h), so no (R, M, h d) tensor exists. Masks
// !in.valid; a row with no valid key gives 0. Runs in fp32 inside a LowPrecisionScope too.
// Returns (R, h d).
// Over kTokenAttentionMaxKeys keys the same function runs unfused (an (R, h, M) tensor).
torch::Tensor Attention(const torch::Tensor& qin, const torch::Tensor& w_q,
                        const torch::Tensor& w_k, const torch::Tensor& w_v,
                        const AttentionInputs& in);

// Additive attention with the same projections and v (h, d): per head, weights = softmax over
// the valid m of v_h . tanh(Wq_h qin + Wk_h x_m), out_h = Wv_h sum_m w_hm x_m. A row with no
// valid key gives 0. fp32 inside a LowPrecisionScope too. Returns (R, h d).
torch::Tensor AdditiveAttention(const torch::Tensor& qin, const torch::Tensor& w_q,
                                const torch::Tensor& w_k, const torch::Tensor& w_v,
                                const torch::Tensor& v, const AttentionInputs& in);

// log density of a = tanh(z), z ~ N(mu, sigma^2), summed over the last dimension: (R, 1).
torch::Tensor TanhGaussianLogProb(const torch::Tensor& z, const torch::Tensor& mu,
                                  const torch::Tensor& log_std);

// Sum of the parameter sizes in bytes (float32).
int64_t ParameterBytes(const torch::nn::Module& m);

}  // namespace skysep::nets
