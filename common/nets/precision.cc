#include "common/nets/precision.h"

#include <fstream>
#include <sstream>

#include <ATen/autocast_mode.h>
#include <ATen/Context.h>

namespace skysep::nets {

Bf16Support DetectBf16Support() {
  Bf16Support s;
  s.onednn = at::hasMKLDNN();
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("flags", 0) != 0) continue;
    std::istringstream words(line.substr(line.find(':') + 1));
    std::string w;
    while (words >> w) {
      if (w == "avx512_bf16" || w == "amx_bf16")
        s.cpu_flags += (s.cpu_flags.empty() ? "" : " ") + w;
    }
    break;  // every core reports the same flags
  }
  return s;
}

PrecisionChoice ResolvePrecision(pb::Precision requested, const Bf16Support& s) {
  const bool native = !s.cpu_flags.empty() && s.onednn;
  const std::string has = !s.cpu_flags.empty()
                              ? "the CPU has " + s.cpu_flags
                              : "the CPU has no native bf16 (avx512_bf16, amx_bf16)";
  const std::string lib = s.onednn ? "LibTorch has oneDNN" : "LibTorch has no oneDNN";
  PrecisionChoice c;
  switch (requested) {
    case pb::FP32:
      c.reason = "learner.precision = fp32";
      break;
    case pb::BF16:
      c.bf16 = true;
      c.reason = native ? "learner.precision = bf16"
                        : "learner.precision = bf16, but " + (s.onednn ? has : lib) +
                              ": bf16 products are emulated and may be slower than fp32";
      break;
    case pb::AUTO:
    default:
      c.bf16 = native;
      c.reason = "auto: " + has + (native ? " and " : ", ") + lib;
      break;
  }
  return c;
}

LowPrecisionScope::LowPrecisionScope(bool bf16) : active_(bf16) {
  if (!active_) return;
  was_enabled_ = at::autocast::is_cpu_enabled();
  at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
  at::autocast::set_cpu_enabled(true);
}

LowPrecisionScope::~LowPrecisionScope() {
  if (!active_) return;
  at::autocast::set_cpu_enabled(was_enabled_);
  if (!was_enabled_) at::autocast::clear_cache();
}

}  // namespace skysep::nets
