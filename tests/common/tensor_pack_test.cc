#include "common/tensor_pack.h"

#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/error.h"
#include "tests/testing/errors.h"

namespace skysep {
namespace {

std::string Floats(std::vector<float> v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
}

// Two tensors as a network would declare them.
struct Table {
  std::string w = Floats({1, 2, 3, 4, 5, 6});
  std::string b = Floats({-1, 0.5f});
  std::vector<TensorSpec> specs = {{"fc1.weight", DType::kFloat32, {2, 3}},
                                   {"fc1.bias", DType::kFloat32, {2}}};
  std::string Pack() const { return PackTensors({{specs[0], w}, {specs[1], b}}); }
};

using testing::ErrorOf;

TEST(TensorPackTest, RoundTripsTheBytesInTheDeclaredOrder) {
  const Table t;
  const std::string bytes = t.Pack();
  const auto views = ReadTensors(bytes, t.specs, "test");
  ASSERT_EQ(views.size(), 2u);
  EXPECT_EQ(views[0], t.w);
  EXPECT_EQ(views[1], t.b);
  const auto listed = ListTensors(bytes, "test");
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(DescribeTensor(listed[0].spec), "fc1.weight (float32 [2, 3])");
  // The layout, by hand: count, then name length, name, dtype, rank, dims, byte count, bytes.
  uint32_t count;
  std::memcpy(&count, bytes.data(), 4);
  EXPECT_EQ(count, 2u);
  EXPECT_EQ(bytes.size(), 4 + (2 + 10 + 1 + 1 + 16 + 8 + 24) + (2 + 8 + 1 + 1 + 8 + 8 + 8));
}

TEST(TensorPackTest, ANetworkOfAnotherShapeDtypeOrNameIsRefusedNamingTheTensor) {
  const Table t;
  const std::string bytes = t.Pack();
  auto specs = t.specs;
  specs[0].shape = {3, 2};
  EXPECT_NE(ErrorOf([&] { ReadTensors(bytes, specs, "f.skyckpt"); }, ErrorCode::kInvalidArgument)
                .find("tensor 0 is fc1.weight (float32 [2, 3]), this network's is fc1.weight "
                      "(float32 [3, 2])"),
            std::string::npos);
  specs = t.specs;
  specs[1].dtype = DType::kInt64;
  EXPECT_NE(
      ErrorOf([&] { ReadTensors(bytes, specs, "f"); }, ErrorCode::kInvalidArgument).find("int64"),
      std::string::npos);
  specs = t.specs;
  specs[1].name = "fc2.bias";
  EXPECT_NE(ErrorOf([&] { ReadTensors(bytes, specs, "f"); }, ErrorCode::kInvalidArgument)
                .find("fc2.bias"),
            std::string::npos);
  specs.pop_back();
  EXPECT_NE(ErrorOf([&] { ReadTensors(bytes, specs, "f"); }, ErrorCode::kInvalidArgument)
                .find("holds 2 tensors, this network has 1"),
            std::string::npos);
}

// A table that declares a huge tensor is refused from its header, before any allocation.
TEST(TensorPackTest, DeclaredSizesAreCheckedAgainstTheDataNotTrusted) {
  const Table t;
  std::string bytes = t.Pack();
  // fc1.weight's first dimension (after count 4, name length 2, name 10, dtype 1, rank 1).
  const size_t dim0 = 4 + 2 + 10 + 2;
  std::string big = bytes;
  const int64_t huge = int64_t{1} << 20;
  std::memcpy(&big[dim0], &huge, 8);
  EXPECT_NE(ErrorOf([&] { ListTensors(big, "f"); }, ErrorCode::kCorrupt).find("bytes for"),
            std::string::npos);
  const int64_t negative = -2;
  std::memcpy(&big[dim0], &negative, 8);
  EXPECT_NE(ErrorOf([&] { ListTensors(big, "f"); }, ErrorCode::kCorrupt).find("negative"),
            std::string::npos);
  // Both dims at 2^62: the product overflows.
  std::string over = bytes;
  const int64_t h62 = int64_t{1} << 62;
  std::memcpy(&over[dim0], &h62, 8);
  std::memcpy(&over[dim0 + 8], &h62, 8);
  EXPECT_NE(ErrorOf([&] { ListTensors(over, "f"); }, ErrorCode::kCorrupt).find("overflowing"),
            std::string::npos);
  // Truncated anywhere; trailing bytes; a count over the limit.
  for (size_t cut = 0; cut < bytes.size(); cut += 7) {
    ErrorOf([&] { ListTensors(bytes.substr(0, cut), "f"); }, ErrorCode::kCorrupt);
  }
  ErrorOf([&] { ListTensors(bytes + "x", "f"); }, ErrorCode::kCorrupt);
  std::string many = bytes;
  const uint32_t n = kMaxTensors + 1;
  std::memcpy(&many[0], &n, 4);
  EXPECT_NE(ErrorOf([&] { ListTensors(many, "f"); }, ErrorCode::kCorrupt).find("over the limit"),
            std::string::npos);
  // A name outside the rule (a path separator is allowed, a quote or a control byte is not).
  std::string name = bytes;
  name[4 + 2 + 3] = '"';
  ErrorOf([&] { ListTensors(name, "f"); }, ErrorCode::kCorrupt);
  std::string dtype = bytes;
  dtype[4 + 2 + 10] = 9;
  EXPECT_NE(ErrorOf([&] { ListTensors(dtype, "f"); }, ErrorCode::kCorrupt).find("unknown dtype"),
            std::string::npos);
}

TEST(TensorPackTest, PackRefusesEntriesThatDoNotDescribeTheirBytes) {
  const Table t;
  ErrorOf([&] { PackTensors({{t.specs[0], t.b}}); }, ErrorCode::kInvalidArgument);
  ErrorOf(
      [&] {
        PackTensors({{{"a b", DType::kFloat32, {2}}, t.b}});
      },
      ErrorCode::kInvalidArgument);
  const std::string scalar(8, '\0');
  EXPECT_EQ(ListTensors(PackTensors({{{"updates", DType::kInt64, {}}, scalar}}), "f").size(), 1u);
}

}  // namespace
}  // namespace skysep
