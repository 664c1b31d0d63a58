#include "export/policy_check.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <onnx/checker.h>
#include <onnx/onnx_pb.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <vector>

#include <fmt/format.h>

#include "common/checkpoint_file.h"
#include "common/error.h"

namespace skysep::exporter {
namespace {

using google::protobuf::ListValue;
using google::protobuf::Struct;
using google::protobuf::Value;

constexpr size_t kMaxJsonBytes = 1u << 20;
constexpr size_t kMaxModelBytes = 1u << 30;

struct Checker {
  std::string file;  // policy.json's path, for messages

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw Error(ErrorCode::kInvalidArgument, fmt::format("{}: {}: {}", file, field, what));
  }
  const Value& Field(const Struct& s, const std::string& key, const std::string& path) const {
    const auto it = s.fields().find(key);
    if (it == s.fields().end()) Fail(path + key, "missing");
    return it->second;
  }
  std::string Text(const Struct& s, const std::string& key, const std::string& path) const {
    const Value& v = Field(s, key, path);
    if (v.kind_case() != Value::kStringValue) Fail(path + key, "must be a string");
    return v.string_value();
  }
  const Struct& Object(const Struct& s, const std::string& key, const std::string& path) const {
    const Value& v = Field(s, key, path);
    if (v.kind_case() != Value::kStructValue) Fail(path + key, "must be an object");
    return v.struct_value();
  }
};

std::string DimText(const Value& v) {
  return v.kind_case() == Value::kStringValue ? "\"" + v.string_value() + "\""
                                              : fmt::format("{:g}", v.number_value());
}

std::string ShapeText(const ListValue& l) {
  std::vector<std::string> parts;
  for (const Value& v : l.values()) parts.push_back(DimText(v));
  return "[" + fmt::format("{}", fmt::join(parts, ", ")) + "]";
}

std::string ModelShape(const onnx::ValueInfoProto& in) {
  std::vector<std::string> parts;
  for (const auto& d : in.type().tensor_type().shape().dim()) {
    parts.push_back(d.has_dim_value() ? std::to_string(d.dim_value())
                                      : "\"" + d.dim_param() + "\"");
  }
  return "[" + fmt::format("{}", fmt::join(parts, ", ")) + "]";
}

}  // namespace

std::string VerifyOnnxPolicy(const std::string& onnx_path) {
  namespace fs = std::filesystem;
  const fs::path model_path(onnx_path);
  const fs::path json_path =
      (model_path.has_parent_path() ? model_path.parent_path() : fs::path(".")) / "policy.json";
  Checker c{json_path.string()};
  const std::string text = ReadBoundedFile(c.file, "policy.json '" + c.file + "'", kMaxJsonBytes);
  Struct doc;
  const auto status = google::protobuf::util::JsonStringToMessage(text, &doc);
  if (!status.ok()) {
    std::string why(status.message());
    std::replace(why.begin(), why.end(), '\n', ' ');
    throw Error(ErrorCode::kParse, fmt::format("{}: not JSON: {}", c.file, why));
  }
  const std::string bytes =
      ReadBoundedFile(onnx_path, "ONNX model '" + onnx_path + "'", kMaxModelBytes);
  onnx::ModelProto model;
  if (!model.ParseFromString(bytes)) {
    throw Error(ErrorCode::kParse, fmt::format("{}: not an ONNX model", onnx_path));
  }
  try {
    onnx::checker::check_model(model);
  } catch (const std::exception& e) {
    throw Error(ErrorCode::kParse,
                fmt::format("{}: onnx::checker refuses it: {}", onnx_path, e.what()));
  }

  if (c.Text(doc, "format", "") != "skysep policy 1") {
    c.Fail("format", "'" + c.Text(doc, "format", "") + "', this skysep reads 'skysep policy 1'");
  }
  const std::string name = c.Text(doc, "model", "");
  if (name != model_path.filename().string()) {
    c.Fail("model",
           fmt::format("'{}', but it sits beside '{}'", name, model_path.filename().string()));
  }
  const Value& opset = c.Field(doc, "opset", "");
  int64_t model_opset = -1;
  for (const auto& o : model.opset_import()) {
    if (o.domain().empty() || o.domain() == "ai.onnx") model_opset = o.version();
  }
  if (opset.kind_case() != Value::kNumberValue || opset.number_value() != model_opset) {
    c.Fail("opset", fmt::format("{}, but the model imports opset {}", DimText(opset), model_opset));
  }

  // Inputs: FNNs name one ("input", "shape"), token models several ("inputs": {name: shape}).
  const Struct& obs = c.Object(doc, "observation", "");
  std::map<std::string, std::pair<std::string, ListValue>> inputs;  // name -> (field, shape)
  if (obs.fields().count("inputs")) {
    for (const auto& [k, v] : c.Object(obs, "inputs", "observation.").fields()) {
      if (v.kind_case() != Value::kListValue) c.Fail("observation.inputs." + k, "must be a shape");
      inputs[k] = {"observation.inputs." + k, v.list_value()};
    }
  } else {
    const Value& shape = c.Field(obs, "shape", "observation.");
    if (shape.kind_case() != Value::kListValue) c.Fail("observation.shape", "must be a list");
    inputs[c.Text(obs, "input", "observation.")] = {"observation.shape", shape.list_value()};
  }
  const auto& graph = model.graph();
  std::string first_input;
  for (const auto& in : graph.input()) {
    const auto it = inputs.find(in.name());
    if (it == inputs.end()) {
      c.Fail("observation",
             fmt::format("does not name the model's input '{}' {}", in.name(), ModelShape(in)));
    }
    const auto& [field, shape] = it->second;
    const auto& dims = in.type().tensor_type().shape().dim();
    bool same = shape.values_size() == dims.size();
    for (int i = 0; same && i < dims.size(); ++i) {
      const Value& v = shape.values(i);
      same = v.kind_case() == Value::kStringValue
                 ? !dims[i].has_dim_value()
                 : v.kind_case() == Value::kNumberValue && dims[i].has_dim_value() &&
                       v.number_value() == dims[i].dim_value();
    }
    if (!same) {
      c.Fail(field, fmt::format("{}, but the model's input '{}' is {}", ShapeText(shape), in.name(),
                                ModelShape(in)));
    }
    if (first_input.empty()) first_input = in.name();
    inputs.erase(it);
  }
  if (!inputs.empty()) {
    c.Fail(inputs.begin()->second.first,
           fmt::format("the model has no input '{}'", inputs.begin()->first));
  }
  // Features: one per column of the first input's last dimension.
  const Value& features = c.Field(obs, "features", "observation.");
  if (features.kind_case() != Value::kListValue) c.Fail("observation.features", "must be a list");
  const auto& first = graph.input(0).type().tensor_type().shape().dim();
  const int64_t width = first.empty() ? -1 : first[first.size() - 1].dim_value();
  if (features.list_value().values_size() != width) {
    c.Fail("observation.features",
           fmt::format("{} features, but the model's input '{}' has {} columns",
                       features.list_value().values_size(), first_input, width));
  }
  // Outputs: the same names both sides.
  const Struct& outputs = c.Object(doc, "outputs", "");
  for (const auto& out : graph.output()) {
    if (!outputs.fields().count(out.name())) {
      c.Fail("outputs", fmt::format("does not describe the model's output '{}'", out.name()));
    }
  }
  if (outputs.fields_size() != graph.output_size()) {
    for (const auto& [k, v] : outputs.fields()) {
      bool found = false;
      for (const auto& out : graph.output()) found |= out.name() == k;
      if (!found) c.Fail("outputs." + k, "the model has no such output");
    }
  }
  return fmt::format("{} agrees with {}: {} {}, inputs {}, outputs {}\n", c.file, onnx_path,
                     c.Text(doc, "architecture", ""), c.Text(doc, "profile", ""),
                     graph.input_size(), graph.output_size());
}

}  // namespace skysep::exporter
