// Fused CPU kernels with their own backward passes: the transformers' attention core, and the
// fp32 output layers that read bf16 hidden activations.
#pragma once

#include <torch/torch.h>

namespace skysep::nets {

// The most keys TokenAttention reads per row.
inline constexpr int64_t kTokenAttentionMaxKeys = 256;

// xbar[r, h, :] = sum_m w[r, h, m] keys[r, m, :], with w = softmax over the valid m of
// scale * qk[r, h, :] . keys[r, m, :]; a row without a valid key gives 0. fp32 only:
// qk (R, H, E), keys (R, M, E), valid (R, M) bool. Differentiable in qk (keys and valid are
// inputs and get no gradient). One pass over each row's keys forward and one backward, with no
// (R, H, M) or (R, H, M, E) temporaries beyond the saved weights.
torch::Tensor TokenAttention(const torch::Tensor& qk, const torch::Tensor& keys,
                             const torch::Tensor& valid, double scale);

// out (R, O) = h (R, H) w^T (O, H) + b (O) in fp32, for bf16 h: the networks' output layers
// (Q; mu and log sigma) inside a LowPrecisionScope, without an fp32 copy of h. Gradients: h's in
// bf16 (as autocast's layers give), w's and b's in fp32 (accumulated in fp32). O <= 8.
torch::Tensor Fp32HeadOfBf16(const torch::Tensor& h, const torch::Tensor& w,
                             const torch::Tensor& b);

}  // namespace skysep::nets
