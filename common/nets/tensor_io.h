// Networks and optimiser states to and from the tensor table (common/tensor_pack.h): the only
// way skysep writes or reads learnt values. A reader builds the network from a validated
// config first; the file must then match it tensor for tensor.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <torch/torch.h>

#include "common/tensor_pack.h"

namespace skysep::nets {

struct NamedTensor {
  std::string name;
  torch::Tensor tensor;  // a live tensor of the network (CPU, float32 / float64 / int64)
};

// `m`'s parameters, then its buffers, in registration order, named "prefix.<name>" ("<name>"
// with an empty prefix).
void AppendModuleTensors(const torch::nn::Module& m, const std::string& prefix,
                         std::vector<NamedTensor>* out);

// The table of `tensors`' current values.
std::string PackNamedTensors(const std::vector<NamedTensor>& tensors);

// Copies the table's values into `tensors`. Everything is checked before any live tensor
// changes: the table against the tensors' names, dtypes and shapes (ReadTensors' errors), and
// every floating value finite (Error(kInvalidArgument) naming the tensor). On any error the
// tensors keep their values. `check`, when given, sees the staged values (same names and
// order) before they are copied in, and may throw to refuse them.
void LoadNamedTensors(
    std::string_view bytes, const std::vector<NamedTensor>& tensors, const std::string& source,
    const std::function<void(const std::vector<NamedTensor>& staged)>& check = nullptr);

// The expected specs of `tensors` (what LoadNamedTensors checks the table against).
std::vector<TensorSpec> SpecsOf(const std::vector<NamedTensor>& tensors);

}  // namespace skysep::nets
