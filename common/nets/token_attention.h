// The transformers' attention core as one fused CPU kernel with its own backward pass.
#pragma once

#include <torch/torch.h>

namespace skysep::nets {

// xbar[r, h, :] = sum_m w[r, h, m] keys[r, m, :], with w = softmax over the valid m of
// scale * qk[r, h, :] . keys[r, m, :]; a row without a valid key gives 0. fp32 only:
// qk (R, H, E), keys (R, M, E), valid (R, M) bool. Differentiable in qk (keys and valid are
// inputs and get no gradient). One pass over each row's keys forward and one backward, with no
// (R, H, M) or (R, H, M, E) temporaries beyond the saved weights.
torch::Tensor TokenAttention(const torch::Tensor& qk, const torch::Tensor& keys,
                             const torch::Tensor& valid, double scale);

}  // namespace skysep::nets
