// Named tensors as plain data: what checkpoints, actor files and weights messages carry (a
// section of common/checkpoint_file.h's container). skysep parses it itself; no archive format
// that can hold code (TorchScript, pickle) is ever read.
//
// Layout, little-endian: u32 count, then per tensor: u16 name length, name (letters, digits,
// '_', '.', '/'), u8 dtype, u8 rank, rank x i64 dims, u64 byte count, raw bytes (row-major).
// A reader states what it expects (names, dtypes, shapes: the network it built from a
// validated config) and the table is checked against that before any byte is copied: no size
// in the data decides an allocation.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace skysep {

enum class DType : uint8_t { kFloat32 = 1, kFloat64 = 2, kInt64 = 3 };
const char* DTypeName(DType d);
size_t DTypeSize(DType d);

inline constexpr size_t kMaxTensorNameBytes = 256;
inline constexpr size_t kMaxTensorRank = 8;
inline constexpr uint32_t kMaxTensors = 65536;

struct TensorSpec {
  std::string name;
  DType dtype = DType::kFloat32;
  std::vector<int64_t> shape;  // {} for a scalar
};

// One tensor of a table: its spec and its bytes (views into data someone else owns).
struct TensorEntry {
  TensorSpec spec;
  std::string_view bytes;
};

// "name (float32 [256, 18])".
std::string DescribeTensor(const TensorSpec& s);
// The element count of `shape`; Error(kCorrupt) when a dimension is negative or the product
// overflows `limit` elements.
int64_t Numel(const std::vector<int64_t>& shape, int64_t limit = int64_t{1} << 40);

// Throws Error(kInvalidArgument) for a name outside the rule, a rank over kMaxTensorRank, or
// bytes whose size is not the shape's.
std::string PackTensors(const std::vector<TensorEntry>& entries);

// The table as written, each entry checked for layout and bounds (names, dtypes, ranks, byte
// counts against the shape and the data); for inspection, `checkpoint info` and the fuzzer.
// Throws Error(kCorrupt) naming `source`.
std::vector<TensorEntry> ListTensors(std::string_view bytes, const std::string& source);

// The bytes of each `expected` tensor, in its order. The table must hold exactly those
// tensors, in that order, with those dtypes and shapes: otherwise Error(kInvalidArgument)
// naming `source`, the tensor and both descriptions (a mismatched network), or Error(kCorrupt)
// for a damaged layout.
std::vector<std::string_view> ReadTensors(std::string_view bytes,
                                          const std::vector<TensorSpec>& expected,
                                          const std::string& source);

}  // namespace skysep
