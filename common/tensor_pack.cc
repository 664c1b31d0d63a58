#include "common/tensor_pack.h"

#include <cstring>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep {
namespace {

template <class T>
void Put(std::string* out, T v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

bool ValidName(std::string_view name) {
  if (name.empty() || name.size() > kMaxTensorNameBytes) return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '/';
    if (!ok) return false;
  }
  return true;
}

bool KnownDType(uint8_t d) { return d >= 1 && d <= 3; }

// Reads the table's entries one at a time, bounds-checked.
class TableReader {
 public:
  TableReader(std::string_view bytes, const std::string& source) : bytes_(bytes), source_(source) {}

  [[noreturn]] void Corrupt(const std::string& why) const {
    throw Error(ErrorCode::kCorrupt, fmt::format("'{}': tensor table: {}", source_, why));
  }

  uint32_t Count() {
    uint32_t n;
    Get(&n, 4, "count");
    if (n > kMaxTensors) Corrupt(fmt::format("{} tensors, over the limit of {}", n, kMaxTensors));
    return n;
  }

  // The next entry; its bytes are checked to be the shape's size and inside the table.
  TensorEntry Next(uint32_t index) {
    TensorEntry e;
    uint16_t name_len;
    Get(&name_len, 2, "name length");
    if (name_len == 0 || name_len > kMaxTensorNameBytes) {
      Corrupt(fmt::format("tensor {}: name of {} bytes (1 to {})", index, name_len,
                          kMaxTensorNameBytes));
    }
    if (name_len > Left()) Corrupt(fmt::format("tensor {}: truncated name", index));
    e.spec.name = std::string(bytes_.substr(pos_, name_len));
    pos_ += name_len;
    if (!ValidName(e.spec.name)) {
      Corrupt(
          fmt::format("tensor {}: a name of characters outside letters, digits, '_', '.', "
                      "'/'",
                      index));
    }
    uint8_t dtype, rank;
    Get(&dtype, 1, "dtype");
    Get(&rank, 1, "rank");
    if (!KnownDType(dtype)) Corrupt(fmt::format("'{}': unknown dtype {}", e.spec.name, dtype));
    e.spec.dtype = static_cast<DType>(dtype);
    if (rank > kMaxTensorRank) {
      Corrupt(fmt::format("'{}': rank {} (at most {})", e.spec.name, rank, kMaxTensorRank));
    }
    e.spec.shape.resize(rank);
    for (auto& d : e.spec.shape) Get(&d, 8, "dimension");
    uint64_t nbytes;
    Get(&nbytes, 8, "byte count");
    int64_t numel = 0;
    try {
      numel = Numel(e.spec.shape);
    } catch (const Error&) {
      Corrupt(fmt::format("'{}': shape has a negative or overflowing dimension", e.spec.name));
    }
    const uint64_t want = static_cast<uint64_t>(numel) * DTypeSize(e.spec.dtype);
    if (nbytes != want) {
      Corrupt(fmt::format("'{}': {} bytes for {}, which needs {}", e.spec.name, nbytes,
                          DescribeTensor(e.spec), want));
    }
    if (nbytes > Left()) Corrupt(fmt::format("'{}': truncated data", e.spec.name));
    e.bytes = bytes_.substr(pos_, nbytes);
    pos_ += nbytes;
    return e;
  }

  void End() const {
    if (pos_ != bytes_.size()) Corrupt("trailing bytes after the last tensor");
  }

 private:
  size_t Left() const { return bytes_.size() - pos_; }
  void Get(void* dst, size_t n, const char* what) {
    if (n > Left()) Corrupt(std::string("truncated ") + what);
    std::memcpy(dst, bytes_.data() + pos_, n);
    pos_ += n;
  }

  std::string_view bytes_;
  const std::string& source_;
  size_t pos_ = 0;
};

}  // namespace

const char* DTypeName(DType d) {
  switch (d) {
    case DType::kFloat32:
      return "float32";
    case DType::kFloat64:
      return "float64";
    case DType::kInt64:
      return "int64";
  }
  return "unknown";
}

size_t DTypeSize(DType d) { return d == DType::kFloat32 ? 4 : 8; }

std::string DescribeTensor(const TensorSpec& s) {
  return fmt::format("{} ({} [{}])", s.name, DTypeName(s.dtype), fmt::join(s.shape, ", "));
}

int64_t Numel(const std::vector<int64_t>& shape, int64_t limit) {
  int64_t n = 1;
  for (const int64_t d : shape) {
    if (d < 0 || (d > 0 && n > limit / d)) {
      throw Error(ErrorCode::kCorrupt, fmt::format("shape [{}]: a dimension is negative or the "
                                                   "product exceeds {} elements",
                                                   fmt::join(shape, ", "), limit));
    }
    n *= d;
  }
  return n;
}

std::string PackTensors(const std::vector<TensorEntry>& entries) {
  if (entries.size() > kMaxTensors) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("{} tensors: at most {}", entries.size(), kMaxTensors));
  }
  size_t total = 4;
  for (const auto& e : entries)
    total += 20 + e.spec.name.size() + 8 * e.spec.shape.size() + e.bytes.size();
  std::string out;
  out.reserve(total);
  Put<uint32_t>(&out, static_cast<uint32_t>(entries.size()));
  for (const auto& e : entries) {
    const TensorSpec& s = e.spec;
    if (!ValidName(s.name)) {
      throw Error(ErrorCode::kInvalidArgument,
                  "tensor name '" + s.name + "': 1-256 letters, digits, '_', '.', '/'");
    }
    if (s.shape.size() > kMaxTensorRank) {
      throw Error(ErrorCode::kInvalidArgument, DescribeTensor(s) + ": rank over 8");
    }
    const uint64_t want = static_cast<uint64_t>(Numel(s.shape)) * DTypeSize(s.dtype);
    if (e.bytes.size() != want) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("{}: {} bytes given, the shape needs {}", DescribeTensor(s),
                              e.bytes.size(), want));
    }
    Put<uint16_t>(&out, static_cast<uint16_t>(s.name.size()));
    out += s.name;
    Put<uint8_t>(&out, static_cast<uint8_t>(s.dtype));
    Put<uint8_t>(&out, static_cast<uint8_t>(s.shape.size()));
    for (const int64_t d : s.shape) Put<int64_t>(&out, d);
    Put<uint64_t>(&out, e.bytes.size());
    out.append(e.bytes.data(), e.bytes.size());
  }
  return out;
}

std::vector<TensorEntry> ListTensors(std::string_view bytes, const std::string& source) {
  TableReader r(bytes, source);
  const uint32_t n = r.Count();
  std::vector<TensorEntry> out;
  for (uint32_t i = 0; i < n; ++i) out.push_back(r.Next(i));
  r.End();
  return out;
}

std::vector<std::string_view> ReadTensors(std::string_view bytes,
                                          const std::vector<TensorSpec>& expected,
                                          const std::string& source) {
  TableReader r(bytes, source);
  const uint32_t n = r.Count();
  if (n != expected.size()) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("'{}' holds {} tensors, this network has {}: it is of another "
                            "network",
                            source, n, expected.size()));
  }
  std::vector<std::string_view> out;
  out.reserve(n);
  for (uint32_t i = 0; i < n; ++i) {
    const TensorEntry e = r.Next(i);
    const TensorSpec& want = expected[i];
    if (e.spec.name != want.name || e.spec.dtype != want.dtype || e.spec.shape != want.shape) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("'{}': tensor {} is {}, this network's is {}", source, i,
                              DescribeTensor(e.spec), DescribeTensor(want)));
    }
    out.push_back(e.bytes);
  }
  r.End();
  return out;
}

}  // namespace skysep
