#include "common/nets/token_attention.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include <ATen/Parallel.h>
#include <ATen/record_function.h>

#include "common/error.h"

namespace skysep::nets {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// The smallest row range worth a second thread: a 2048-row batch runs on one (waking a second
// costs more than it saves there). Also the chunk of Fp32Head's ordered weight-gradient sums.
constexpr int64_t kGrain = 4096;

// exp(x) for x <= 0 (softmax arguments after subtracting the maximum): x = n ln 2 + f, exp(f) by
// a degree-6 polynomial on |f| <= ln 2 / 2, 2^n through the exponent bits; below -87 it gives
// exp(-87) ~ 1.6e-38. Relative error at most 2.6e-7 on [-87, 0] (measured against std::exp on
// 8.7 M points). Branch-free so that loops over it vectorise.
inline float ExpNonPositive(float x) {
  x = std::max(x, -87.f);
  // Round to nearest for x <= 0 by truncation (vectorises without SSE4.1's round).
  const float n = static_cast<float>(static_cast<int32_t>(x * 1.44269504088896341f - 0.5f));
  const float f = x - n * 0.693145751953125f - n * 1.428606765330187e-06f;
  float p = 1.3888889e-3f;
  p = p * f + 8.3333333e-3f;
  p = p * f + 4.1666667e-2f;
  p = p * f + 1.6666667e-1f;
  p = p * f + 0.5f;
  p = p * f + 1.f;
  p = p * f + 1.f;
  const int32_t bits = (static_cast<int32_t>(n) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

// The row loops. Each row's keys are transposed into a local (E, M) block so that every inner
// loop runs over the keys with unit stride and vectorises (this file is compiled with
// reassociation allowed, common/nets/CMakeLists.txt). MP > 0: the keys are padded to MP with
// masked zeros, a trip count known at compile time (no loop remainders); MP = 0: m itself.
// m <= kMaxKeys, e <= kMaxE.
constexpr int64_t kMaxKeys = kTokenAttentionMaxKeys, kMaxE = 8;

template <int MP>
void ForwardRows(const float* q, const float* k, const bool* v, float* x, float* wp, int64_t r,
                 int64_t h, int64_t m, int64_t e, float s) {
  const int64_t mp = MP > 0 ? MP : m;
  at::parallel_for(0, r, kGrain, [&](int64_t begin, int64_t end) {
    alignas(64) float kt[kMaxE][kMaxKeys] = {};
    alignas(64) float score[kMaxKeys];
    alignas(64) float mask[kMaxKeys] = {};
    for (int64_t row = begin; row < end; ++row) {
      const float* kr = k + row * m * e;
      const bool* vr = v + row * m;
      int64_t valid = 0;
      for (int64_t j = 0; j < m; ++j) {
        mask[j] = vr[j] ? 1.f : 0.f;
        valid += vr[j];
        for (int64_t c = 0; c < e; ++c) kt[c][j] = kr[j * e + c];
      }
      if (valid == 0) continue;  // no valid key: 0
      for (int64_t hh = 0; hh < h; ++hh) {
        const float* qr = q + (row * h + hh) * e;
        for (int64_t j = 0; j < mp; ++j) score[j] = 0.f;
        for (int64_t c = 0; c < e; ++c) {
          const float qc = qr[c] * s;
          for (int64_t j = 0; j < mp; ++j) score[j] += qc * kt[c][j];
        }
        float best = -std::numeric_limits<float>::max();
        for (int64_t j = 0; j < mp; ++j) best = std::max(best, mask[j] > 0.f ? score[j] : best);
        float sum = 0.f;
        for (int64_t j = 0; j < mp; ++j) {
          score[j] = mask[j] * ExpNonPositive(std::min(score[j] - best, 0.f));
          sum += score[j];
        }
        const float inv = 1.f / sum;
        for (int64_t j = 0; j < mp; ++j) score[j] *= inv;
        float* wr = wp + (row * h + hh) * m;
        for (int64_t j = 0; j < m; ++j) wr[j] = score[j];
        float* xr = x + (row * h + hh) * e;
        for (int64_t c = 0; c < e; ++c) {
          float acc = 0.f;
          for (int64_t j = 0; j < mp; ++j) acc += score[j] * kt[c][j];
          xr[c] = acc;
        }
      }
    }
  });
}

template <int MP>
void BackwardRows(const float* k, const float* wp, const float* gp, float* dq, int64_t r, int64_t h,
                  int64_t m, int64_t e, float s) {
  const int64_t mp = MP > 0 ? MP : m;
  at::parallel_for(0, r, kGrain, [&](int64_t begin, int64_t end) {
    alignas(64) float kt[kMaxE][kMaxKeys] = {};
    alignas(64) float wl[kMaxKeys] = {};
    alignas(64) float dw[kMaxKeys];
    for (int64_t row = begin; row < end; ++row) {
      const float* kr = k + row * m * e;
      for (int64_t j = 0; j < m; ++j) {
        for (int64_t c = 0; c < e; ++c) kt[c][j] = kr[j * e + c];
      }
      for (int64_t hh = 0; hh < h; ++hh) {
        const float* wr = wp + (row * h + hh) * m;
        for (int64_t j = 0; j < m; ++j) wl[j] = wr[j];
        const float* gr = gp + (row * h + hh) * e;
        float* dr = dq + (row * h + hh) * e;
        for (int64_t j = 0; j < mp; ++j) dw[j] = 0.f;
        for (int64_t c = 0; c < e; ++c) {
          const float gc = gr[c];
          for (int64_t j = 0; j < mp; ++j) dw[j] += gc * kt[c][j];
        }
        float mean = 0.f;
        for (int64_t j = 0; j < mp; ++j) mean += wl[j] * dw[j];
        for (int64_t j = 0; j < mp; ++j) dw[j] = wl[j] * (dw[j] - mean) * s;
        for (int64_t c = 0; c < e; ++c) {
          float acc = 0.f;
          for (int64_t j = 0; j < mp; ++j) acc += dw[j] * kt[c][j];
          dr[c] = acc;
        }
      }
    }
  });
}

class TokenAttentionFn : public torch::autograd::Function<TokenAttentionFn> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& qk_in,
                               const torch::Tensor& keys_in, const torch::Tensor& valid_in,
                               double scale) {
    RECORD_FUNCTION("skysep::TokenAttention", std::vector<c10::IValue>());
    const auto qk = qk_in.contiguous();
    const auto keys = keys_in.contiguous();
    const auto valid = valid_in.contiguous();
    const int64_t r = qk.size(0), h = qk.size(1), e = qk.size(2), m = keys.size(1);
    auto xbar = torch::zeros({r, h, e}, qk.options());
    auto w = torch::zeros({r, h, m}, qk.options());
    const float* q = qk.data_ptr<float>();
    const float* k = keys.data_ptr<float>();
    const bool* v = valid.data_ptr<bool>();
    float* x = xbar.data_ptr<float>();
    float* wp = w.data_ptr<float>();
    const float s = static_cast<float>(scale);
    if (m <= 24) {
      ForwardRows<24>(q, k, v, x, wp, r, h, m, e, s);
    } else if (m <= 48) {
      ForwardRows<48>(q, k, v, x, wp, r, h, m, e, s);
    } else {
      ForwardRows<0>(q, k, v, x, wp, r, h, m, e, s);
    }
    ctx->save_for_backward({keys, w});
    ctx->saved_data["scale"] = scale;
    return xbar;
  }

  // dL/dw_m = g . k_m; dL/ds_m = w_m (dL/dw_m - sum_j w_j dL/dw_j); dL/dqk = scale sum_m dL/ds_m
  // k_m.
  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto& keys = saved[0];
    const auto& w = saved[1];
    const auto g = grads[0].contiguous();
    const int64_t r = w.size(0), h = w.size(1), m = w.size(2), e = keys.size(2);
    auto dqk = torch::zeros({r, h, e}, g.options());
    const float* k = keys.data_ptr<float>();
    const float* wp = w.data_ptr<float>();
    const float* gp = g.data_ptr<float>();
    float* dq = dqk.data_ptr<float>();
    const float s = static_cast<float>(ctx->saved_data["scale"].toDouble());
    if (m <= 24) {
      BackwardRows<24>(k, wp, gp, dq, r, h, m, e, s);
    } else if (m <= 48) {
      BackwardRows<48>(k, wp, gp, dq, r, h, m, e, s);
    } else {
      BackwardRows<0>(k, wp, gp, dq, r, h, m, e, s);
    }
    return {dqk, torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

constexpr int64_t kMaxOut = 8, kMaxHidden = 4096;

inline float FromBf16(uint16_t bits) {
  const uint32_t u = static_cast<uint32_t>(bits) << 16;
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

// Round to nearest even, as c10::BFloat16 does; a NaN stays a NaN.
inline uint16_t ToBf16(float f) {
  if (f != f) return 0x7FC0;
  uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return static_cast<uint16_t>((u + ((u >> 16) & 1) + 0x7FFFu) >> 16);
}

class Fp32HeadFn : public torch::autograd::Function<Fp32HeadFn> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& h_in,
                               const torch::Tensor& w_in, const torch::Tensor& b_in) {
    RECORD_FUNCTION("skysep::Fp32Head", std::vector<c10::IValue>());
    const auto h = h_in.contiguous();
    const auto w = w_in.contiguous();
    const auto b = b_in.contiguous();
    const int64_t r = h.size(0), n = h.size(1), o = w.size(0);
    auto out = torch::empty({r, o}, w.options());
    const auto* hp = reinterpret_cast<const uint16_t*>(h.data_ptr<at::BFloat16>());
    const float* wp = w.data_ptr<float>();
    const float* bp = b.data_ptr<float>();
    float* op = out.data_ptr<float>();
    at::parallel_for(0, r, kGrain, [&](int64_t begin, int64_t end) {
      alignas(64) float hf[kMaxHidden];
      for (int64_t row = begin; row < end; ++row) {
        const uint16_t* hr = hp + row * n;
        for (int64_t c = 0; c < n; ++c) hf[c] = FromBf16(hr[c]);
        for (int64_t k = 0; k < o; ++k) {
          const float* wk = wp + k * n;
          float acc = 0.f;
          for (int64_t c = 0; c < n; ++c) acc += hf[c] * wk[c];
          op[row * o + k] = acc + bp[k];
        }
      }
    });
    ctx->save_for_backward({h, w});
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto& h = saved[0];
    const auto& w = saved[1];
    const auto g = grads[0].contiguous();
    const int64_t r = h.size(0), n = h.size(1), o = w.size(0);
    const auto* hp = reinterpret_cast<const uint16_t*>(h.data_ptr<at::BFloat16>());
    const float* wp = w.data_ptr<float>();
    const float* gp = g.data_ptr<float>();
    torch::Tensor dh, dw, db;
    if (ctx->needs_input_grad(0)) {
      dh = torch::empty({r, n}, h.options());
      auto* dp = reinterpret_cast<uint16_t*>(dh.data_ptr<at::BFloat16>());
      at::parallel_for(0, r, kGrain, [&](int64_t begin, int64_t end) {
        alignas(64) float acc[kMaxHidden];
        for (int64_t row = begin; row < end; ++row) {
          for (int64_t c = 0; c < n; ++c) acc[c] = 0.f;
          for (int64_t k = 0; k < o; ++k) {
            const float gk = gp[row * o + k];
            const float* wk = wp + k * n;
            for (int64_t c = 0; c < n; ++c) acc[c] += gk * wk[c];
          }
          uint16_t* dr = dp + row * n;
          for (int64_t c = 0; c < n; ++c) dr[c] = ToBf16(acc[c]);
        }
      });
    }
    if (ctx->needs_input_grad(1) || ctx->needs_input_grad(2)) {
      // Per-chunk partial sums over rows, added up in chunk order (deterministic).
      const int64_t chunks = (r + kGrain - 1) / kGrain;
      auto partial = torch::zeros({chunks, o, n + 1}, w.options());
      float* pp = partial.data_ptr<float>();
      at::parallel_for(0, chunks, 1, [&](int64_t cb, int64_t ce) {
        alignas(64) float hf[kMaxHidden];
        for (int64_t chunk = cb; chunk < ce; ++chunk) {
          float* acc = pp + chunk * o * (n + 1);
          for (int64_t row = chunk * kGrain; row < std::min(r, (chunk + 1) * kGrain); ++row) {
            const uint16_t* hr = hp + row * n;
            for (int64_t c = 0; c < n; ++c) hf[c] = FromBf16(hr[c]);
            for (int64_t k = 0; k < o; ++k) {
              const float gk = gp[row * o + k];
              float* ak = acc + k * (n + 1);
              for (int64_t c = 0; c < n; ++c) ak[c] += gk * hf[c];
              ak[n] += gk;
            }
          }
        }
      });
      const auto total = partial.sum(0);  // (o, n + 1)
      dw = total.slice(1, 0, n).contiguous();
      db = total.select(1, n).contiguous();
    }
    return {dh, dw, db};
  }
};

}  // namespace

torch::Tensor Fp32HeadOfBf16(const torch::Tensor& h, const torch::Tensor& w,
                             const torch::Tensor& b) {
  SKYSEP_CHECK(h.dim() == 2 && w.dim() == 2 && b.dim() == 1 && h.size(1) == w.size(1) &&
                   b.size(0) == w.size(0) && w.size(0) <= kMaxOut && h.size(1) <= kMaxHidden,
               "Fp32HeadOfBf16: h (R, H), w (O, H), b (O), O <= 8, H <= 4096");
  SKYSEP_CHECK(h.scalar_type() == torch::kBFloat16 && w.scalar_type() == torch::kFloat &&
                   b.scalar_type() == torch::kFloat,
               "Fp32HeadOfBf16: bf16 h, fp32 w and b");
  return Fp32HeadFn::apply(h, w, b);
}

torch::Tensor TokenAttention(const torch::Tensor& qk, const torch::Tensor& keys,
                             const torch::Tensor& valid, double scale) {
  SKYSEP_CHECK(qk.dim() == 3 && keys.dim() == 3 && valid.dim() == 2 && qk.size(0) == keys.size(0) &&
                   qk.size(2) == keys.size(2) && valid.size(0) == keys.size(0) &&
                   valid.size(1) == keys.size(1),
               "TokenAttention: shapes qk (R, H, E), keys (R, M, E), valid (R, M)");
  SKYSEP_CHECK(keys.size(1) <= kMaxKeys && keys.size(2) <= kMaxE,
               "TokenAttention: at most 256 keys of at most 8 values");
  SKYSEP_CHECK(qk.scalar_type() == torch::kFloat && keys.scalar_type() == torch::kFloat &&
                   valid.scalar_type() == torch::kBool,
               "TokenAttention: fp32 qk and keys, bool valid");
  return TokenAttentionFn::apply(qk, keys, valid, scale);
}

}  // namespace skysep::nets
