#include "common/nets/tensor_io.h"

#include <cstring>

#include "common/error.h"

namespace skysep::nets {
namespace {

DType DTypeOf(const torch::Tensor& t, const std::string& name) {
  switch (t.scalar_type()) {
    case torch::kFloat:
      return DType::kFloat32;
    case torch::kDouble:
      return DType::kFloat64;
    case torch::kLong:
      return DType::kInt64;
    default:
      SKYSEP_CHECK(false, "tensor '" + name + "' has a dtype the tensor table does not carry");
  }
  return DType::kFloat32;
}

torch::ScalarType ScalarTypeOf(DType d) {
  switch (d) {
    case DType::kFloat32:
      return torch::kFloat;
    case DType::kFloat64:
      return torch::kDouble;
    case DType::kInt64:
      return torch::kLong;
  }
  return torch::kFloat;
}

}  // namespace

void AppendModuleTensors(const torch::nn::Module& m, const std::string& prefix,
                         std::vector<NamedTensor>* out) {
  const auto name = [&](const std::string& key) {
    return prefix.empty() ? key : prefix + "." + key;
  };
  for (const auto& p : m.named_parameters()) out->push_back({name(p.key()), p.value()});
  for (const auto& b : m.named_buffers()) out->push_back({name(b.key()), b.value()});
}

std::vector<TensorSpec> SpecsOf(const std::vector<NamedTensor>& tensors) {
  std::vector<TensorSpec> specs;
  specs.reserve(tensors.size());
  for (const auto& t : tensors) {
    specs.push_back({t.name, DTypeOf(t.tensor, t.name), t.tensor.sizes().vec()});
  }
  return specs;
}

std::string PackNamedTensors(const std::vector<NamedTensor>& tensors) {
  const std::vector<TensorSpec> specs = SpecsOf(tensors);
  std::vector<torch::Tensor> held;  // contiguous CPU copies the entries view
  std::vector<TensorEntry> entries;
  held.reserve(tensors.size());
  for (size_t i = 0; i < tensors.size(); ++i) {
    held.push_back(tensors[i].tensor.detach().to(torch::kCPU).contiguous());
    const torch::Tensor& c = held.back();
    entries.push_back(
        {specs[i], std::string_view(static_cast<const char*>(c.data_ptr()),
                                    static_cast<size_t>(c.numel()) * c.element_size())});
  }
  return PackTensors(entries);
}

void LoadNamedTensors(std::string_view bytes, const std::vector<NamedTensor>& tensors,
                      const std::string& source,
                      const std::function<void(const std::vector<NamedTensor>&)>& check) {
  const std::vector<TensorSpec> specs = SpecsOf(tensors);
  const std::vector<std::string_view> data = ReadTensors(bytes, specs, source);
  // Staged first (sizes are the network's, never the file's), then copied in at once.
  std::vector<NamedTensor> staged;
  staged.reserve(tensors.size());
  for (size_t i = 0; i < tensors.size(); ++i) {
    torch::Tensor t =
        torch::empty(specs[i].shape, torch::TensorOptions(ScalarTypeOf(specs[i].dtype)));
    std::memcpy(t.data_ptr(), data[i].data(), data[i].size());
    if (t.is_floating_point() && !torch::isfinite(t).all().item<bool>()) {
      throw Error(ErrorCode::kInvalidArgument,
                  "'" + source + "': tensor '" + specs[i].name + "' is not finite");
    }
    staged.push_back({specs[i].name, std::move(t)});
  }
  if (check) check(staged);
  torch::NoGradGuard g;
  for (size_t i = 0; i < tensors.size(); ++i) {
    torch::Tensor live = tensors[i].tensor;
    live.copy_(staged[i].tensor);
  }
}

}  // namespace skysep::nets
