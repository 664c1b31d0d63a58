# Portable policies: a checkpoint's actor as ONNX (Debian's libonnx-dev) and policy.json.
skysep_require(ONNX "libonnx-dev")
skysep_library(NAME export
  SRCS onnx_export.cc policy_check.cc
  DEPS skysep::learner onnx onnx_proto)
