// Which arithmetic the learner's matrix products use, and the scope that applies it. Torch-free.
#pragma once

#include <string>

#include "proto/config.pb.h"

namespace skysep::nets {

struct PrecisionChoice {
  bool bf16 = false;
  std::string reason;  // why: "auto: the CPU has avx512_bf16 and LibTorch has oneDNN", ...
  const char* name() const { return bf16 ? "bf16" : "fp32"; }
};

// What this machine offers: the CPU's native bf16 flags ("avx512_bf16", "amx_bf16"; empty when
// none) and whether LibTorch was built with oneDNN.
struct Bf16Support {
  std::string cpu_flags;
  bool onednn = false;
};
Bf16Support DetectBf16Support();

// Resolves learner.precision: AUTO picks bf16 when `support` has both a CPU flag and oneDNN.
// An explicit BF16 is honoured either way (the reason then warns that it may be slow).
PrecisionChoice ResolvePrecision(pb::Precision requested, const Bf16Support& support);

// While alive and `bf16`, LibTorch's CPU autocast runs matrix products in bfloat16 on this
// thread; at exit the previous state is restored and the cast cache cleared (weights change
// between scopes). With `bf16` false it does nothing.
class LowPrecisionScope {
 public:
  explicit LowPrecisionScope(bool bf16);
  ~LowPrecisionScope();
  LowPrecisionScope(const LowPrecisionScope&) = delete;
  LowPrecisionScope& operator=(const LowPrecisionScope&) = delete;

 private:
  bool active_;
  bool was_enabled_ = false;
};

}  // namespace skysep::nets
