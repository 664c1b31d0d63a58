// A format-1 checkpoint's networks (LibTorch's TorchScript archive: a zip of a pickle, its
// tensors' raw storages and the module classes' TorchScript source) read as data, for
// `skysep checkpoint upgrade` alone. Nothing in the archive is run:
// - every code file must be a bare class declaration (attributes and types, as LibTorch's C++
//   serializer writes them); one holding anything else (a method, `__setstate__`) is refused;
// - the pickle runs on a small machine of its own that knows the opcodes LibTorch writes and
//   five globals (the module classes, three storage types, OrderedDict, _rebuild_tensor_v2);
//   any other global, opcode or call is refused;
// - tensors are views of stored (uncompressed) records, bounds-checked and contiguous.
// Torch-free, so the fuzzer covers it.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>

#include "common/tensor_pack.h"

namespace skysep::learner {

// A leaf of the archive's module tree.
struct LegacyValue {
  enum class Kind { kTensor, kInt, kFloat, kString, kBool, kNone } kind = Kind::kNone;
  TensorEntry tensor;  // kTensor: a view into the archive's bytes (spec.name is the key)
  int64_t i = 0;       // kInt, kBool
  double f = 0;        // kFloat
  std::string s;       // kString
};

inline constexpr size_t kMaxLegacyCodeBytes = 1 << 20;

// The archive's leaves keyed by their dotted path ("actor.fc1.weight",
// "actor_opt.state.0x55d0.step"). Throws Error(kCorrupt) naming `source` and what is wrong:
// not a zip, a compressed or out-of-bounds record, code, a refused global or opcode.
std::map<std::string, LegacyValue> ReadLegacyArchive(std::string_view zip,
                                                     const std::string& source);

}  // namespace skysep::learner
