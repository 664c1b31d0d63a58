// Reading an exported policy back: policy.json and the ONNX model beside it must agree, as a
// program that flies the two files assumes.
#pragma once

#include <string>

namespace skysep::exporter {

// Reads `onnx_path` (checked with onnx::checker) and the policy.json beside it, and checks that
// they describe one policy: its format, its model's file name and opset, every input the model
// takes with its shape (numbers as fixed sizes, names as dynamic ones), as many features as the
// observation's last dimension, and every output. Returns a one-line summary. Throws
// Error(kNotFound) for a missing file, Error(kParse) for JSON or ONNX that does not parse
// (naming the file and, for JSON, the position), and Error(kInvalidArgument) naming the
// policy.json field, its value and what the model has when they disagree.
std::string VerifyOnnxPolicy(const std::string& onnx_path);

}  // namespace skysep::exporter
