#include "export/onnx_export.h"

#include <onnx/checker.h>
#include <onnx/onnx_pb.h>

#include <cstring>
#include <filesystem>
#include <vector>

#include <fmt/format.h>
#include <torch/torch.h>

#include "common/build_info.h"
#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/json.h"
#include "common/nets/featurize.h"
#include "common/sim/env.h"
#include "common/sim/observation.h"
#include "common/sim/params.h"
#include "learner/checkpoint.h"

namespace skysep::exporter {
namespace {
namespace fs = std::filesystem;

constexpr int kOpset = 13;
constexpr const char* kCheckMagic = "SKYSEPOX";
// Held-out scenarios for the recorded observations: far from any training stream's seeds.
constexpr uint64_t kCheckSeed = 1000;

std::string CheckpointOf(const std::string& path) {
  if (!fs::is_directory(path)) return path;
  const fs::path actor = fs::path(path) / learner::kActorFile;
  if (fs::exists(actor)) return actor.string();
  return (fs::path(path) / learner::kCheckpointFile).string();
}

// A graph under construction: initialisers from float vectors, nodes by op type.
class Graph {
 public:
  explicit Graph(onnx::GraphProto* g) : g_(g) {}

  const std::string& Init(const std::string& name, const std::vector<int64_t>& dims,
                          const float* data) {
    onnx::TensorProto* t = g_->add_initializer();
    t->set_name(name);
    t->set_data_type(onnx::TensorProto::FLOAT);
    int64_t n = 1;
    for (const int64_t d : dims) {
      t->add_dims(d);
      n *= d;
    }
    t->set_raw_data(std::string(reinterpret_cast<const char*>(data), n * sizeof(float)));
    return t->name();
  }
  std::string Init(const std::string& name, const torch::Tensor& tensor) {
    const torch::Tensor c = tensor.detach().to(torch::kFloat).contiguous();
    return Init(name, c.sizes().vec(), c.data_ptr<float>());
  }
  std::string Scalar(const std::string& name, float v) { return Init(name, {}, &v); }

  std::string Node(const std::string& op, const std::vector<std::string>& in,
                   const std::string& out, int64_t trans_b = -1) {
    onnx::NodeProto* n = g_->add_node();
    n->set_op_type(op);
    n->set_name(out);
    for (const auto& i : in) n->add_input(i);
    n->add_output(out);
    if (trans_b >= 0) {
      onnx::AttributeProto* a = n->add_attribute();
      a->set_name("transB");
      a->set_type(onnx::AttributeProto::INT);
      a->set_i(trans_b);
    }
    return out;
  }
  // y = x W^T + b, with W and b from `linear`'s weight and bias.
  std::string Linear(const std::string& x, const torch::nn::Module& linear,
                     const std::string& name) {
    const auto p = linear.named_parameters();
    return Node("Gemm", {x, Init(name + ".weight", p["weight"]), Init(name + ".bias", p["bias"])},
                name + ".out", 1);
  }
  void Io(bool input, const std::string& name, int64_t width) {
    onnx::ValueInfoProto* v = input ? g_->add_input() : g_->add_output();
    v->set_name(name);
    auto* t = v->mutable_type()->mutable_tensor_type();
    t->set_elem_type(onnx::TensorProto::FLOAT);
    t->mutable_shape()->add_dim()->set_dim_param("batch");
    t->mutable_shape()->add_dim()->set_dim_value(width);
  }

 private:
  onnx::GraphProto* g_;
};

const torch::nn::Module& Child(const nets::Actor& actor, const std::string& name) {
  for (const auto& c : actor->named_children()) {
    if (c.key() == name) return *c.value();
  }
  throw Error(ErrorCode::kInternal, "the actor has no layer '" + name + "'");
}

// The FNN actor (networks.h, ActorImpl): normalise, fc1, ReLU, fc2, ReLU, then the heads
// mu = tanh(W_mu h + b), action = tanh(mu), log_std = -20 + 11 (tanh(W_s h + b) + 1).
std::string FnnModel(const learner::LoadedActor& a, const sim::ColumnScaling& scaling) {
  onnx::ModelProto m;
  m.set_ir_version(onnx::IR_VERSION);
  m.set_producer_name("skysep");
  m.set_producer_version(kVersion);
  m.set_doc_string("skysep actor (" +
                   std::string(nets::ArchitectureName(a.meta.config.learner().architecture())) +
                   "); see policy.json");
  onnx::OperatorSetIdProto* op = m.add_opset_import();
  op->set_domain("");
  op->set_version(kOpset);
  onnx::GraphProto* g = m.mutable_graph();
  g->set_name("skysep_actor");
  Graph gr(g);
  const int64_t d = a.actor->spec().obs_dim;
  gr.Io(true, "observation", d);
  const std::string mean = gr.Init("obs_mean", {d}, scaling.mean.data());
  const std::string inv = gr.Init("obs_inv_std", {d}, scaling.inv_std.data());
  // As sim::ColumnScaling::Apply: (v - mean) * inv_std, in float.
  std::string x = gr.Node("Mul", {gr.Node("Sub", {"observation", mean}, "centred"), inv}, "x");
  x = gr.Node("Relu", {gr.Linear(x, Child(a.actor, "fc1"), "fc1")}, "h1");
  x = gr.Node("Relu", {gr.Linear(x, Child(a.actor, "fc2"), "fc2")}, "h2");
  const std::string mu = gr.Node("Tanh", {gr.Linear(x, Child(a.actor, "mu"), "mu_layer")}, "mu");
  gr.Node("Tanh", {mu}, "action");
  const std::string s =
      gr.Node("Tanh", {gr.Linear(x, Child(a.actor, "log_std"), "log_std_layer")}, "log_std_tanh");
  const std::string plus1 = gr.Node("Add", {s, gr.Scalar("one", 1.0f)}, "log_std_plus1");
  const std::string times = gr.Node("Mul", {plus1, gr.Scalar("eleven", 11.0f)}, "log_std_x11");
  gr.Node("Add", {times, gr.Scalar("minus_twenty", -20.0f)}, "log_std");
  for (const char* out : {"action", "mu", "log_std"}) gr.Io(false, out, nets::kActionDim);
  try {
    onnx::checker::check_model(m);
  } catch (const std::exception& e) {
    throw Error(ErrorCode::kInternal,
                std::string("the exported model fails onnx::checker: ") + e.what());
  }
  return m.SerializeAsString();
}

std::string UnitOf(const std::string& feature) {
  const std::string f = feature.substr(feature.rfind('.') + 1);
  if (f.rfind("sin", 0) == 0 || f.rfind("cos", 0) == 0) return "1";
  if (f == "v" || f.rfind("vx", 0) == 0 || f.rfind("vy", 0) == 0 || f.rfind("dvx", 0) == 0 ||
      f.rfind("dvy", 0) == 0)
    return "m/s";
  if (f == "track") return "rad";
  return "m";
}

std::string PolicyJson(const learner::LoadedActor& a, const std::string& checkpoint,
                       const std::string& onnx_name, const sim::EnvParams& p,
                       const sim::ColumnScaling& scaling) {
  const pb::Config& c = a.meta.config;
  const sim::ObsView view = nets::ViewOf(c.learner().architecture());
  const std::vector<std::string> names = sim::ObsFeatureNames(view, p);
  std::vector<std::string> features;
  for (size_t i = 0; i < names.size(); ++i) {
    features.push_back(
        fmt::format("      {{\"name\": {}, \"unit\": {}, \"mean\": {:.9g}, \"std\": {:.9g}}}",
                    JsonString(names[i]), JsonString(UnitOf(names[i])), scaling.mean[i],
                    1.0 / static_cast<double>(scaling.inv_std[i])));
  }
  const pb::EnvConfig& e = c.env();
  return fmt::format(
      R"json({{
  "format": "skysep policy 1",
  "model": {},
  "opset": {},
  "architecture": {},
  "profile": {},
  "skysep_version": {},
  "skysep_commit": {},
  "checkpoint": {{"file": {}, "episodes": {}, "updates": {}, "seed": {}, "net_spec": {}}},
  "observation": {{
    "input": "observation",
    "shape": ["batch", {}],
    "dtype": "float32",
    "rows": "one per aircraft: its own features, then its {} nearest neighbours' (docs/simulator.md, Observations)",
    "normalisation": "inside the graph: (value - mean) / std per feature, the statistics the policy was trained with",
    "features": [
{}
    ]
  }},
  "outputs": {{
    "action": "the deterministic action, [-1, 1] x 2: heading change, speed change (batch x 2)",
    "mu": "the Gaussian's mean before the tanh; a sampled action is tanh(mu + exp(log_std) * N(0, 1))",
    "log_std": "the Gaussian's log standard deviation, in (-20, 2)"
  }},
  "action": {{
    "every_s": {},
    "heading_change_deg": "action[0] x {} (added to the heading each decision)",
    "speed_change_mps": "action[1] x {} (added to the airspeed each decision), then clamped to [{}, {}] m/s"
  }},
  "env": {{"separation_m": {}, "aircraft": {}, "airspace_area_m2": {}, "episode_steps": {}}}
}}
)json",
      JsonString(onnx_name), kOpset, JsonString(nets::ArchitectureName(c.learner().architecture())),
      JsonString(sim::ProfileName(e.profile())), JsonString(kVersion), JsonString(GitCommit()),
      JsonString(checkpoint), a.meta.counters.episodes, a.meta.counters.updates, c.run().seed(),
      JsonString(nets::DescribeSpec(a.actor->spec())), names.size(), sim::kNeighbours,
      fmt::join(features, ",\n"), e.dt_s(), e.max_heading_change_deg(), e.max_speed_change_mps(),
      e.min_speed_mps(), e.max_speed_mps(), e.separation_m(), p.num_aircraft, e.airspace_area_m2(),
      e.episode_steps());
}

struct Loaded {
  std::string checkpoint;
  sim::EnvParams params;
  learner::LoadedActor actor;
};

Loaded Load(const std::string& path) {
  Loaded l;
  l.checkpoint = CheckpointOf(path);
  const learner::CheckpointMeta meta = learner::ReadCheckpointMeta(l.checkpoint);
  const pb::Architecture arch = meta.config.learner().architecture();
  if (arch != pb::ABS_FNN && arch != pb::REL_FNN) {
    throw Error(ErrorCode::kNotImplemented,
                "export --onnx of " + std::string(nets::ArchitectureName(arch)) +
                    " is not built yet: the FNN architectures (abs-fnn, rel-fnn) are");
  }
  l.params = sim::ResolveEnvParams(meta.config.env());
  l.actor = learner::LoadActorFor(l.checkpoint, l.params);
  return l;
}

// `rows` raw observations of the policy's own flights on held-out scenarios (every 5th step),
// and LibTorch's action, mu and log_std for each.
std::string CheckRecord(Loaded& l, int64_t rows) {
  const sim::ObsView view = nets::ViewOf(l.actor.meta.config.learner().architecture());
  const int64_t d = l.actor.actor->spec().obs_dim;
  std::vector<float> obs;
  obs.reserve(static_cast<size_t>(rows * d));
  sim::Env env(l.params, kCheckSeed);
  std::vector<float> buf;
  std::vector<double> actions;
  torch::NoGradGuard g;
  while (static_cast<int64_t>(obs.size()) < rows * d) {
    if (env.step_index() < 0 || env.done()) env.Reset();
    const int n = env.num_aircraft();
    buf.resize(static_cast<size_t>(n * d));
    sim::BuildObservation(view, l.params, env.scene(), env.kinematics(), buf);
    if (env.step_index() % 5 == 0) {
      const size_t take = std::min(buf.size(), static_cast<size_t>(rows * d) - obs.size());
      obs.insert(obs.end(), buf.begin(), buf.begin() + static_cast<long>(take));
    }
    const sim::Scene scene = env.scene();
    const auto out = l.actor.actor->forward(l.actor.featurizer->AllAircraft({&scene, 1}), true);
    const auto act = out.action.to(torch::kDouble).contiguous();
    actions.assign(act.data_ptr<double>(), act.data_ptr<double>() + act.numel());
    env.Step(actions);
  }
  // LibTorch on the recorded rows, normalised as the featurizer does.
  torch::Tensor x = torch::from_blob(obs.data(), {rows, d}, torch::kFloat).clone();
  l.actor.normalizer->For(view).Apply(std::span<float>(x.data_ptr<float>(), rows * d));
  nets::NetInput in;
  in.x = x;
  const auto out = l.actor.actor->forward(in, true);
  // mu and log_std from the same layers the forward pass uses.
  const auto layer = [&](const char* name, const torch::Tensor& v) {
    const auto p = Child(l.actor.actor, name).named_parameters();
    return torch::linear(v, p["weight"], p["bias"]);
  };
  const auto h = torch::relu(layer("fc2", torch::relu(layer("fc1", x))));
  const auto mu_t = torch::tanh(layer("mu", h));
  const auto ls = -20.0 + 11.0 * (torch::tanh(layer("log_std", h)) + 1.0);
  const torch::Tensor expected = torch::cat({out.action, mu_t, ls}, 1).contiguous();
  std::string bytes = kCheckMagic;
  const uint32_t header[2] = {static_cast<uint32_t>(rows), static_cast<uint32_t>(d)};
  bytes.append(reinterpret_cast<const char*>(header), sizeof header);
  bytes.append(reinterpret_cast<const char*>(obs.data()), obs.size() * sizeof(float));
  bytes.append(reinterpret_cast<const char*>(expected.data_ptr<float>()),
               static_cast<size_t>(expected.numel()) * sizeof(float));
  return bytes;
}

OnnxPolicy Build(const Loaded& l, const std::string& onnx_name) {
  const sim::ObsView view = nets::ViewOf(l.actor.meta.config.learner().architecture());
  const sim::ColumnScaling& scaling = l.actor.normalizer->For(view);
  return {FnnModel(l.actor, scaling),
          PolicyJson(l.actor, l.checkpoint, onnx_name, l.params, scaling)};
}

}  // namespace

OnnxPolicy ExportOnnx(const std::string& path) { return Build(Load(path), "policy.onnx"); }

std::string WriteOnnxPolicy(const std::string& path, const std::string& out, int64_t check_rows) {
  Loaded l = Load(path);
  const fs::path onnx(out);
  const fs::path json =
      (onnx.has_parent_path() ? onnx.parent_path() : fs::path(".")) / "policy.json";
  const OnnxPolicy p = Build(l, onnx.filename().string());
  std::error_code ec;
  if (onnx.has_parent_path()) fs::create_directories(onnx.parent_path(), ec);
  WriteFileAtomic(onnx.string(), p.model);
  WriteFileAtomic(json.string(), p.policy_json);
  std::string wrote = onnx.string() + "\n" + json.string() + "\n";
  if (check_rows > 0) {
    const std::string check = onnx.string() + ".check.bin";
    WriteFileAtomic(check, CheckRecord(l, check_rows));
    wrote += check + "\n";
  }
  return wrote;
}

}  // namespace skysep::exporter
