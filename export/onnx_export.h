// Portable policies: a checkpoint's actor as an ONNX model (built with Debian's libonnx, checked
// with onnx::checker) and policy.json beside it, so that a program with only the two files can
// fly the policy: the observation's layout, units and normalisation, the outputs and the
// action's scaling, the profile, the architecture, skysep's version and the checkpoint's
// metadata.
#pragma once

#include <cstdint>
#include <string>

namespace skysep::exporter {

struct OnnxPolicy {
  std::string model;        // the serialised onnx.ModelProto
  std::string policy_json;  // its description
};

// The actor of the checkpoint at `path` (a checkpoint file, or a run directory: its
// actor.skyckpt, else its checkpoint.skyckpt). FNNs: input "observation" (batch x obs_dim, the
// raw features as skysep builds them; the graph normalises them). Both transformers (dot or
// additive attention) and rel-gru with the clean networks, and the published code's relative
// transformer, over every aircraft: inputs "tokens" (scenes x aircraft x 8) and "mask" (scenes x
// aircraft, bool). Outputs "action" (the deterministic action
// in
// [-1, 1]^2), "mu" and "log_std" (the Gaussian before the tanh, for a sampled action
// tanh(mu + exp(log_std) * noise)), per row or per aircraft; batch, scenes and aircraft are
// dynamic. Other architectures throw Error(kNotImplemented); a damaged or mismatched file what
// the checkpoint loader throws.
OnnxPolicy ExportOnnx(const std::string& path);

// Writes `out` and policy.json beside it (atomically), and with `check_rows` > 0
// `out`.check.bin: that many observations recorded from held-out scenarios flown by the policy
// itself, and LibTorch's outputs for them, for checking another runtime against (layout in
// docs/export.md). Returns the paths written, one a line.
std::string WriteOnnxPolicy(const std::string& path, const std::string& out, int64_t check_rows);

}  // namespace skysep::exporter
