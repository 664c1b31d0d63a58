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
  std::string Ints(const std::string& name, const std::vector<int64_t>& v) {
    onnx::TensorProto* t = g_->add_initializer();
    t->set_name(name);
    t->set_data_type(onnx::TensorProto::INT64);
    t->add_dims(static_cast<int64_t>(v.size()));
    t->set_raw_data(std::string(reinterpret_cast<const char*>(v.data()), v.size() * 8));
    return name;
  }
  // A node with integer or integer-list attributes.
  std::string Op(const std::string& op, const std::vector<std::string>& in, const std::string& out,
                 const std::vector<std::pair<std::string, std::vector<int64_t>>>& ints = {},
                 bool list = true) {
    onnx::NodeProto* n = g_->add_node();
    n->set_op_type(op);
    n->set_name(out);
    for (const auto& i : in) n->add_input(i);
    n->add_output(out);
    for (const auto& [k, v] : ints) {
      onnx::AttributeProto* a = n->add_attribute();
      a->set_name(k);
      if (list) {
        a->set_type(onnx::AttributeProto::INTS);
        for (const int64_t x : v) a->add_ints(x);
      } else {
        a->set_type(onnx::AttributeProto::INT);
        a->set_i(v.at(0));
      }
    }
    return out;
  }
  // A node with several outputs ("" for an omitted one); attributes are the caller's.
  onnx::NodeProto* Raw(const std::string& op, const std::vector<std::string>& in,
                       const std::vector<std::string>& out) {
    onnx::NodeProto* n = g_->add_node();
    n->set_op_type(op);
    n->set_name(op + "." + out.back());
    for (const auto& i : in) n->add_input(i);
    for (const auto& o : out) n->add_output(o);
    return n;
  }
  // Columns [a, b) of the last axis.
  std::string Cols(const std::string& x, int64_t a, int64_t b, const std::string& out) {
    return Op("Slice", {x, Ints(out + ".s", {a}), Ints(out + ".e", {b}), Ints(out + ".ax", {-1})},
              out);
  }
  // y = x W^T + b on the last axis of a tensor of any rank.
  std::string Dense(const std::string& x, const torch::nn::Module& linear,
                    const std::string& name) {
    const auto p = linear.named_parameters();
    const std::string w = Init(name + ".weight_t", p["weight"].t().contiguous());
    return Op("Add", {Op("MatMul", {x, w}, name + ".mm"), Init(name + ".bias", p["bias"])},
              name + ".out");
  }
  void Io3(bool input, const std::string& name, int elem, int64_t width) {
    onnx::ValueInfoProto* v = input ? g_->add_input() : g_->add_output();
    v->set_name(name);
    auto* t = v->mutable_type()->mutable_tensor_type();
    t->set_elem_type(elem);
    t->mutable_shape()->add_dim()->set_dim_param("scenes");
    t->mutable_shape()->add_dim()->set_dim_param("aircraft");
    if (width > 0) t->mutable_shape()->add_dim()->set_dim_value(width);
  }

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

onnx::ModelProto NewModel(const learner::LoadedActor& a) {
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
  m.mutable_graph()->set_name("skysep_actor");
  return m;
}

std::string Checked(onnx::ModelProto& m) {
  try {
    onnx::checker::check_model(m);
  } catch (const std::exception& e) {
    throw Error(ErrorCode::kInternal,
                std::string("the exported model fails onnx::checker: ") + e.what());
  }
  return m.SerializeAsString();
}

// The FNN actor (networks.h, ActorImpl): normalise, fc1, ReLU, fc2, ReLU, then the heads
// mu = tanh(W_mu h + b), action = tanh(mu), log_std = -20 + 11 (tanh(W_s h + b) + 1).
std::string FnnModel(const learner::LoadedActor& a, const sim::ColumnScaling& scaling) {
  onnx::ModelProto m = NewModel(a);
  Graph gr(m.mutable_graph());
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
  return Checked(m);
}

// Pairs (i, j) of a per-aircraft column v (B,N,1): v_j - v_i (B,N,N), i the query (axis 1).
std::string Pairwise(Graph& gr, const std::string& v, const std::string& out) {
  return gr.Op("Sub", {gr.Op("Transpose", {v}, v + ".j", {{"perm", {0, 2, 1}}}), v}, out);
}

// The distance map f(r) = sigmoid(2 - 5 r) (networks.h, eq. 5 in its logistic form).
std::string DistanceMap(Graph& gr, const std::string& r) {
  return gr.Op(
      "Sigmoid",
      {gr.Op("Sub", {gr.Scalar("two", 2.0f), gr.Op("Mul", {gr.Scalar("five", 5.0f), r}, "r5")},
             "2m5r")},
      "f");
}

// Per-pair values (B,N,N) stacked into key tokens (B,N,N,k).
std::string StackKeys(Graph& gr, const std::vector<std::string>& values) {
  std::vector<std::string> parts;
  for (const auto& t : values) {
    parts.push_back(gr.Op("Unsqueeze", {t, gr.Ints(t + ".axis", {-1})}, t + ".u"));
  }
  return gr.Op("Concat", parts, "keys", {{"axis", {-1}}}, false);
}

// The tokens' first 7 values normalised with the abs_tokens statistics (the encoder's
// token_mean and token_inv_std buffers): (B,N,7).
std::string NormalisedTokens(Graph& gr, const torch::OrderedDict<std::string, torch::Tensor>& b) {
  return gr.Op(
      "Mul",
      {gr.Op("Sub", {gr.Cols("tokens", 0, 7, "raw7"), gr.Init("token_mean", b["token_mean"])},
             "centred"),
       gr.Init("token_inv_std", b["token_inv_std"])},
      "norm");
}

// rel-gru's state (GruEncoder): keys (B,N,N,5) of every pair, valid (B,N,N). Sorted nearest first
// by the raw positions' squared distance (SelectKeys), invalid keys last; ONNX's GRU
// (linear_before_reset: PyTorch's formula) in reverse over each row's valid prefix. (B,N,H).
std::string GruState(Graph& gr, const torch::nn::Module& enc, const std::string& keys,
                     const std::string& valid) {
  const auto p = enc.named_parameters();
  const int64_t h = nets::kGruHidden;
  const auto sq = [&](int64_t c, const std::string& name) {
    const std::string d = Pairwise(gr, gr.Cols("tokens", c, c + 1, name), name + ".d");
    return gr.Op("Mul", {d, d}, name + ".d2");
  };
  const std::string d2 = gr.Op("Add", {sq(0, "gx"), sq(1, "gy")}, "dist2");  // (B,N,N)
  const std::string order = gr.Op("Where", {valid, d2, gr.Scalar("inf", INFINITY)}, "order");
  const std::string shape = gr.Op("Shape", {"tokens"}, "gshape");
  const std::string n = gr.Op("Gather", {shape, gr.Ints("g1", {1})}, "gn");  // [N]
  onnx::NodeProto* topk = gr.Raw("TopK", {order, n}, {"sorted_d2", "sorted_idx"});
  for (const auto& [k, v] :
       std::vector<std::pair<const char*, int64_t>>{{"axis", -1}, {"largest", 0}, {"sorted", 1}}) {
    onnx::AttributeProto* at = topk->add_attribute();
    at->set_name(k);
    at->set_type(onnx::AttributeProto::INT);
    at->set_i(v);
  }
  const std::string idx5 =
      gr.Op("Expand",
            {gr.Op("Unsqueeze", {"sorted_idx", gr.Ints("gax", {-1})}, "sorted_idx_u"),
             gr.Op("Shape", {keys}, "keys_shape")},
            "sorted_idx5");
  const std::string sorted_keys =
      gr.Op("GatherElements", {keys, idx5}, "sorted_keys", {{"axis", {2}}}, false);  // (B,N,N,5)
  const std::string lens =
      gr.Op("Reshape",
            {gr.Op("ReduceSum",
                   {gr.Op("Cast", {valid}, "valid_i", {{"to", {onnx::TensorProto::INT32}}}, false),
                    gr.Ints("lax", {-1})},
                   "lens2", {{"keepdims", {0}}}, false),
             gr.Ints("flat", {-1})},
            "lens");  // (B*N,) int32
  const std::string rows_shape = gr.Op("Concat", {gr.Ints("m1", {-1}), n, gr.Ints("e5", {5})},
                                       "rows_shape", {{"axis", {0}}}, false);
  const std::string x =
      gr.Op("Transpose", {gr.Op("Reshape", {sorted_keys, rows_shape}, "seq_rows")}, "seq",
            {{"perm", {1, 0, 2}}});  // (N, B*N, 5)
  // PyTorch's gates are (r, z, n); ONNX's (z, r, h).
  const auto zrh = [&](const torch::Tensor& t) {
    return torch::cat({t.slice(0, h, 2 * h), t.slice(0, 0, h), t.slice(0, 2 * h, 3 * h)}, 0);
  };
  const std::string w = gr.Init("gru_W", zrh(p["gru.weight_ih"]).unsqueeze(0).contiguous());
  const std::string r = gr.Init("gru_R", zrh(p["gru.weight_hh"]).unsqueeze(0).contiguous());
  const std::string b =
      gr.Init("gru_B",
              torch::cat({zrh(p["gru.bias_ih"]), zrh(p["gru.bias_hh"])}).unsqueeze(0).contiguous());
  onnx::NodeProto* g = gr.Raw("GRU", {x, w, r, b, lens}, {"", "gru_h"});
  const auto attr = [&](const char* k, int64_t v) {
    onnx::AttributeProto* at = g->add_attribute();
    at->set_name(k);
    at->set_type(onnx::AttributeProto::INT);
    at->set_i(v);
  };
  attr("hidden_size", h);
  attr("linear_before_reset", 1);
  onnx::AttributeProto* dir = g->add_attribute();
  dir->set_name("direction");
  dir->set_type(onnx::AttributeProto::STRING);
  dir->set_s("reverse");
  const std::string out_shape = gr.Op(
      "Concat",
      {gr.Op("Slice", {shape, gr.Ints("s0", {0}), gr.Ints("s2", {2})}, "bn"), gr.Ints("hdim", {h})},
      "state_shape", {{"axis", {0}}}, false);
  return gr.Op("Reshape", {"gru_h", out_shape}, "gru_state");  // (B,N,H)
}

// The clean transformers reading every other aircraft (networks.h, 3 and 4; networks.cc,
// AbsAttentionEncoder, RelPairTokens, Attention, AdditiveAttention, ValueProjection), for whole
// scenes: inputs "tokens" (scenes x aircraft x 8, the raw per-aircraft tokens) and "mask"
// (scenes x aircraft, true for a real aircraft); outputs per aircraft. Both dimensions dynamic.
// Relative: query (v, sin d, cos d), keys the pair tokens in the query's frame (e = 5).
// Absolute: query the ownship's 7 normalised values, keys the others' normalised (x, y, vx, vy)
// (e = 4), the same for every query. Dot or additive attention.
// rel-gru (`gru`): the relative pair tokens of every other real aircraft, nearest first by
// distance (TopK; the invalid last), through ONNX's GRU run in reverse over each row's valid
// prefix: farthest first, nearest last, as GruEncoder's cell skips the invalid keys it puts
// first; then [final state, query].
std::string TransformerModel(const learner::LoadedActor& a, bool relative, bool additive,
                             bool gru = false, bool atcenv = false) {
  onnx::ModelProto m = NewModel(a);
  Graph gr(m.mutable_graph());
  gr.Io3(true, "tokens", onnx::TensorProto::FLOAT, nets::kTokenDim);
  gr.Io3(true, "mask", onnx::TensorProto::BOOL, 0);
  const torch::nn::Module& enc = Child(a.actor, "encoder");
  const auto p = enc.named_parameters();
  const auto b = enc.named_buffers();
  std::string keys, query;
  int64_t e = 0;
  if (atcenv) {
    // The published code's relative transformer (AtcenvRelAttentionEncoder): query = [7
    // normalised values, raw track]; differences of normalised (x, y, vx, vy) rotated
    // counter-clockwise by pi/2 - psi_j (the key's track); keys [x/r, y/r, vx, vy, f(r)].
    e = 5;
    const std::string norm = NormalisedTokens(gr, b);  // (B,N,7)
    const std::string trk = gr.Cols("tokens", 7, 8, "track");
    query = gr.Op("Concat", {norm, trk}, "query", {{"axis", {-1}}}, false);  // (B,N,8)
    const auto pair = [&](int64_t c, const std::string& name) {
      return Pairwise(gr, gr.Cols(norm, c, c + 1, name), "d" + name);
    };
    const std::string dx = pair(0, "x"), dy = pair(1, "y"), dvx = pair(2, "vx"),
                      dvy = pair(3, "vy");
    const std::string theta = gr.Op("Sub",
                                    {gr.Scalar("half_pi", static_cast<float>(M_PI / 2)),
                                     gr.Op("Transpose", {trk}, "track.j", {{"perm", {0, 2, 1}}})},
                                    "theta");  // (B,1,N): the key's
    const std::string c = gr.Op("Cos", {theta}, "cos_theta"),
                      sn = gr.Op("Sin", {theta}, "sin_theta");
    const auto rotate = [&](const std::string& u, const std::string& v, const std::string& name,
                            std::string* ru, std::string* rv) {
      *ru = gr.Op("Sub", {gr.Op("Mul", {u, c}, name + "u.c"), gr.Op("Mul", {v, sn}, name + "v.s")},
                  name + "_u");
      *rv = gr.Op("Add", {gr.Op("Mul", {u, sn}, name + "u.s"), gr.Op("Mul", {v, c}, name + "v.c")},
                  name + "_v");
    };
    std::string x, y, vx, vy;
    rotate(dx, dy, "pos", &x, &y);
    rotate(dvx, dvy, "vel", &vx, &vy);
    const std::string r =
        gr.Op("Sqrt",
              {gr.Op("Add", {gr.Op("Mul", {x, x}, "x2"), gr.Op("Mul", {y, y}, "y2")}, "r2")}, "r");
    // 1 / r where r > 0, else 0 (coincident aircraft, padding).
    const std::string inv_r = gr.Op(
        "Where",
        {gr.Op("Greater", {r, gr.Scalar("zero_f", 0.0f)}, "r_pos"),
         gr.Op("Div",
               {gr.Scalar("one_f", 1.0f), gr.Op("Max", {r, gr.Scalar("tiny", 1e-12f)}, "r_c")},
               "r_inv"),
         gr.Scalar("zero_g", 0.0f)},
        "inv_r");
    keys = StackKeys(gr, {gr.Op("Mul", {x, inv_r}, "x_r"), gr.Op("Mul", {y, inv_r}, "y_r"), vx, vy,
                          DistanceMap(gr, r)});  // (B,N,N,5)
  } else if (relative) {
    e = 5;
    const auto col = [&](int64_t c, const std::string& name) {
      return gr.Cols("tokens", c, c + 1, name);
    };
    const auto pair = [&](const std::string& c) { return Pairwise(gr, c, "d" + c); };
    const std::string dx = pair(col(0, "x")), dy = pair(col(1, "y"));
    const std::string dvx = pair(col(2, "vx")), dvy = pair(col(3, "vy"));
    const std::string trk = col(7, "track");
    const std::string st = gr.Op("Sin", {trk}, "sin_track"), ct = gr.Op("Cos", {trk}, "cos_track");
    const std::string lu =
        gr.Scalar("length_unit", static_cast<float>(1.0 / nets::kRelDistanceUnitM));
    const std::string vu =
        gr.Scalar("speed_unit", static_cast<float>(1.0 / nets::kRelSpeedUnitMps));
    const auto rot = [&](const std::string& u, const std::string& v, bool fwd,
                         const std::string& unit, const std::string& name) {
      // forward: u sin + v cos; left: v sin - u cos.
      const std::string first = gr.Op("Mul", {fwd ? u : v, st}, name + ".a");
      const std::string second = gr.Op("Mul", {fwd ? v : u, ct}, name + ".b");
      return gr.Op("Mul", {gr.Op(fwd ? "Add" : "Sub", {first, second}, name + ".s"), unit}, name);
    };
    const std::string fwd = rot(dx, dy, true, lu, "fwd"), left = rot(dx, dy, false, lu, "left");
    const std::string vfwd = rot(dvx, dvy, true, vu, "vfwd"),
                      vleft = rot(dvx, dvy, false, vu, "vleft");
    const std::string r =
        gr.Op("Sqrt",
              {gr.Op("Add", {gr.Op("Mul", {fwd, fwd}, "fwd2"), gr.Op("Mul", {left, left}, "left2")},
                     "r2")},
              "r");
    keys = StackKeys(gr, {fwd, left, vfwd, vleft, DistanceMap(gr, r)});  // (B,N,N,5)
    // Query: normalised (v, sin d, cos d).
    query = gr.Op(
        "Mul",
        {gr.Op("Sub", {gr.Cols("tokens", 4, 7, "qraw"), gr.Init("query_mean", b["query_mean"])},
               "qc"),
         gr.Init("query_inv_std", b["query_inv_std"])},
        "query");
  } else {
    e = 4;
    const std::string norm = NormalisedTokens(gr, b);  // (B,N,7)
    query = norm;
    keys = gr.Op("Unsqueeze", {gr.Cols(norm, 0, 4, "norm4"), gr.Ints("axk", {1})},
                 "keys");  // (B,1,N,4): every query reads the same keys
  }
  // Valid keys: real aircraft other than the query.
  const auto scalar = [&](const std::string& v, const std::string& name) {
    return gr.Op("Squeeze", {v, gr.Ints(name + ".axes", {0})}, name);
  };
  const std::string n = scalar(
      gr.Op("Gather", {gr.Op("Shape", {"tokens"}, "shape"), gr.Ints("one_i", {1})}, "n1"), "n");
  const std::string idx = gr.Op(
      "Range", {scalar(gr.Ints("zero_v", {0}), "zero"), n, scalar(gr.Ints("one_v", {1}), "step")},
      "idx");
  const std::string self = gr.Op("Equal",
                                 {gr.Op("Unsqueeze", {idx, gr.Ints("ax1", {1})}, "idx_i"),
                                  gr.Op("Unsqueeze", {idx, gr.Ints("ax0", {0})}, "idx_j")},
                                 "self");
  const std::string valid = gr.Op(
      "And",
      {gr.Op("Unsqueeze", {"mask", gr.Ints("ax1b", {1})}, "mask_j"), gr.Op("Not", {self}, "other")},
      "valid");         // (B,N,N)
  std::string encoded;  // (B,N,*): the attention heads, or the GRU's final state
  if (gru) {
    encoded = GruState(gr, enc, keys, valid);
  } else {
    // Attention with the key projection on the query side: W_qk = Wk_h^T Wq_h.
    const torch::Tensor wq = p["w_q.weight"], wk = p["w_k.weight"], wv = p["w_v.weight"];
    const int64_t d = wk.size(0) / nets::kHeads;
    std::string score;
    if (!additive) {
      const torch::Tensor w_qk =
          torch::bmm(wk.view({nets::kHeads, d, e}).transpose(1, 2), wq.view({nets::kHeads, d, -1}))
              .reshape({nets::kHeads * e, -1});
      const std::string qk =
          gr.Op("Reshape",
                {gr.Op("MatMul", {query, gr.Init("w_qk_t", w_qk.t().contiguous())}, "qk_flat"),
                 gr.Ints("qk_shape", {0, 0, nets::kHeads, e})},
                "qk");  // (B,N,H,e)
      score =
          gr.Op("Mul",
                {gr.Op("MatMul", {keys, gr.Op("Transpose", {qk}, "qk_t", {{"perm", {0, 1, 3, 2}}})},
                       "dots"),
                 gr.Scalar("scale", static_cast<float>(1.0 / std::sqrt(static_cast<double>(d))))},
                "score");  // (B,N,N,H)
    } else {
      // score_h = v_h . tanh(Wq_h q + Wk_h x_m), no scaling.
      const std::string qp =
          gr.Op("Reshape",
                {gr.Op("MatMul", {query, gr.Init("w_q_t", wq.t().contiguous())}, "qp_flat"),
                 gr.Ints("qp_shape", {0, 0, 1, nets::kHeads, d})},
                "qp");  // (B,N,1,H,d)
      const std::string kp =
          gr.Op("Reshape",
                {gr.Op("MatMul", {keys, gr.Init("w_k_t", wk.t().contiguous())}, "kp_flat"),
                 gr.Ints("kp_shape", {0, 0, 0, nets::kHeads, d})},
                "kp");  // (B,N|1,N,H,d)
      score = gr.Op(
          "ReduceSum",
          {gr.Op("Mul",
                 {gr.Op("Tanh", {gr.Op("Add", {qp, kp}, "qkp")}, "tqkp"), gr.Init("v", p["v"])},
                 "vt"),
           gr.Ints("sum_axis", {-1})},
          "score", {{"keepdims", {0}}}, false);  // (B,N,N,H)
    }
    const std::string valid4 = gr.Op("Unsqueeze", {valid, gr.Ints("ax3", {-1})}, "valid4");
    // As MaskedSoftmax: a finite fill, then zeroed (a row with no valid key gives 0).
    const std::string w = gr.Op(
        "Mul",
        {gr.Op("Softmax", {gr.Op("Where", {valid4, score, gr.Scalar("fill", -1e30f)}, "masked")},
               "soft", {{"axis", {2}}}, false),
         gr.Op("Cast", {valid4}, "valid4f", {{"to", {onnx::TensorProto::FLOAT}}}, false)},
        "weights");
    const std::string xbar = gr.Op(
        "MatMul", {gr.Op("Transpose", {w}, "weights_t", {{"perm", {0, 1, 3, 2}}}), keys}, "xbar");
    std::vector<torch::Tensor> blocks;
    for (int64_t h = 0; h < nets::kHeads; ++h) blocks.push_back(wv.slice(0, h * d, (h + 1) * d));
    const std::string att = gr.Op(
        "MatMul",
        {gr.Op("Reshape", {xbar, gr.Ints("xbar_shape", {0, 0, nets::kHeads * e})}, "xbar_flat"),
         gr.Init("w_v_block_t", torch::block_diag(blocks).t().contiguous())},
        "attention");
    encoded = att;
  }
  std::string x = gr.Op("Concat", {encoded, query}, "features", {{"axis", {-1}}}, false);
  x = gr.Op("Relu", {gr.Dense(x, Child(a.actor, "fc1"), "fc1")}, "h1");
  x = gr.Op("Relu", {gr.Dense(x, Child(a.actor, "fc2"), "fc2")}, "h2");
  const std::string mu = gr.Op("Tanh", {gr.Dense(x, Child(a.actor, "mu"), "mu_layer")}, "mu");
  gr.Op("Tanh", {mu}, "action");
  const std::string s2 =
      gr.Op("Tanh", {gr.Dense(x, Child(a.actor, "log_std"), "log_std_layer")}, "log_std_tanh");
  gr.Op("Add",
        {gr.Op("Mul",
               {gr.Op("Add", {s2, gr.Scalar("one", 1.0f)}, "log_std_plus1"),
                gr.Scalar("eleven", 11.0f)},
               "log_std_x11"),
         gr.Scalar("minus_twenty", -20.0f)},
        "log_std");
  for (const char* out : {"action", "mu", "log_std"}) {
    gr.Io3(false, out, onnx::TensorProto::FLOAT, nets::kActionDim);
  }
  return Checked(m);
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
  const bool tokens =
      c.learner().architecture() != pb::ABS_FNN && c.learner().architecture() != pb::REL_FNN;
  // The transformers read the raw per-aircraft tokens (8 values; the absolute one ignores the
  // track).
  const std::vector<std::string> names =
      sim::ObsFeatureNames(tokens ? sim::ObsView::kRelTokens : view, p);
  std::vector<std::string> features;
  for (size_t i = 0; i < names.size(); ++i) {
    features.push_back(tokens ? fmt::format("      {{\"name\": {}, \"unit\": {}}}",
                                            JsonString(names[i]), JsonString(UnitOf(names[i])))
                              : fmt::format("      {{\"name\": {}, \"unit\": {}, \"mean\": "
                                            "{:.9g}, \"std\": {:.9g}}}",
                                            JsonString(names[i]), JsonString(UnitOf(names[i])),
                                            scaling.mean[i],
                                            1.0 / static_cast<double>(scaling.inv_std[i])));
  }
  const std::string observation =
      tokens ? fmt::format(R"json({{
    "inputs": {{"tokens": ["scenes", "aircraft", {}], "mask": ["scenes", "aircraft"]}},
    "dtype": "tokens float32, mask bool (true for a real aircraft; padding rows give outputs to ignore)",
    "rows": "one token per aircraft of each scene; every aircraft is a query that reads every other real aircraft of its scene (docs/learner.md)",
    "normalisation": {},
    "features": [
{}
    ]
  }})json",
                           names.size(),
                           JsonString(c.learner().architecture() != pb::ABS_TRANSFORMER
                                          ? "inside the graph: the query's (v, sin_drift, "
                                            "cos_drift) by the statistics the policy was trained "
                                            "with; the others' positions and velocities in the "
                                            "query's frame, / 26479 m and / 50 m/s"
                                          : "inside the graph: x, y, vx, vy, v, sin_drift, "
                                            "cos_drift by the statistics the policy was trained "
                                            "with (the track is not read)"),
                           fmt::join(features, ",\n"))
             : fmt::format(R"json({{
    "input": "observation",
    "shape": ["batch", {}],
    "dtype": "float32",
    "rows": "one per aircraft: its own features, then its {} nearest neighbours' (docs/simulator.md, Observations)",
    "normalisation": "inside the graph: (value - mean) / std per feature, the statistics the policy was trained with",
    "features": [
{}
    ]
  }})json",
                           names.size(), sim::kNeighbours, fmt::join(features, ",\n"));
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
  "observation": {},
  "outputs": {{
    "action": "the deterministic action, [-1, 1] x 2: heading change, speed change ({} x 2)",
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
      JsonString(nets::DescribeSpec(a.actor->spec())), observation,
      tokens ? "scenes x aircraft" : "batch", e.dt_s(), e.max_heading_change_deg(),
      e.max_speed_change_mps(), e.min_speed_mps(), e.max_speed_mps(), e.separation_m(),
      p.num_aircraft, e.airspace_area_m2(), e.episode_steps());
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
  const pb::LearnerConfig& lc = meta.config.learner();
  const pb::Architecture arch = lc.architecture();
  const bool clean = lc.networks() == pb::LearnerConfig::CLEAN;
  const bool transformer =
      lc.attention_k() == 0 &&
      (((arch == pb::REL_TRANSFORMER || arch == pb::ABS_TRANSFORMER || arch == pb::REL_GRU) &&
        clean) ||
       (arch == pb::REL_TRANSFORMER && lc.attention() == pb::LearnerConfig::DOT));
  if (arch != pb::ABS_FNN && arch != pb::REL_FNN && !transformer) {
    throw Error(ErrorCode::kNotImplemented,
                "export --onnx of " +
                    nets::DescribeSpec(learner::LoadActorFor(
                                           l.checkpoint, sim::ResolveEnvParams(meta.config.env()))
                                           .actor->spec()) +
                    (lc.attention_k() > 0 ? fmt::format(" attention_k={}", lc.attention_k()) : "") +
                    " is not built yet: abs-fnn, rel-fnn, both transformers (clean networks, "
                    "dot or additive attention) and rel-gru, over every aircraft, are");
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

// Transformers: scenes of 5, 20 and 80 aircraft at the training density (about `rows` tokens in
// all), flown by the policy on held-out scenarios (every 5th step), and LibTorch's actions. One
// file checks the aircraft dimension too.
std::string CheckRecordTokens(const Loaded& l, int64_t rows) {
  std::string bytes = "SKYSEPOT";
  const auto put32 = [&](uint32_t v) { bytes.append(reinterpret_cast<const char*>(&v), 4); };
  const auto put = [&](const torch::Tensor& t) {
    const torch::Tensor c = t.to(torch::kFloat).contiguous();
    bytes.append(reinterpret_cast<const char*>(c.data_ptr<float>()),
                 static_cast<size_t>(c.numel()) * sizeof(float));
  };
  const std::vector<int> sizes = {5, 20, 80};
  put32(static_cast<uint32_t>(sizes.size()));
  torch::NoGradGuard g;
  for (const int n : sizes) {
    pb::EnvConfig env = l.actor.meta.config.env();
    env.clear_num_aircraft_min();
    env.set_airspace_area_m2(env.airspace_area_m2() * n / l.params.num_aircraft);
    env.set_num_aircraft(n);
    const sim::EnvParams p = sim::ResolveEnvParams(env);
    learner::LoadedActor a = learner::LoadActorFor(l.checkpoint, p);
    sim::Env flight(p, kCheckSeed);
    const int64_t want =
        std::max<int64_t>(1, (rows / static_cast<int64_t>(sizes.size()) + n - 1) / n);
    std::vector<sim::Scene> scenes;
    std::vector<double> actions;
    while (static_cast<int64_t>(scenes.size()) < want) {
      if (flight.step_index() < 0 || flight.done()) flight.Reset();
      const sim::Scene scene = flight.scene();
      if (flight.step_index() % 5 == 0) scenes.push_back(scene);
      const auto act = a.actor->forward(a.featurizer->AllAircraft({&scene, 1}), true)
                           .action.to(torch::kDouble)
                           .contiguous();
      actions.assign(act.data_ptr<double>(), act.data_ptr<double>() + act.numel());
      flight.Step(actions);
    }
    const nets::NetInput in = a.featurizer->AllAircraft(scenes);
    const torch::Tensor action = a.actor->forward(in, true).action;
    put32(static_cast<uint32_t>(scenes.size()));
    put32(static_cast<uint32_t>(n));
    put(in.x);
    put(in.mask);
    put(action);
  }
  return bytes;
}

OnnxPolicy Build(const Loaded& l, const std::string& onnx_name) {
  const sim::ObsView view = nets::ViewOf(l.actor.meta.config.learner().architecture());
  const sim::ColumnScaling& scaling = l.actor.normalizer->For(view);
  const pb::Architecture arch = l.actor.meta.config.learner().architecture();
  const bool additive = l.actor.meta.config.learner().attention() == pb::LearnerConfig::ADDITIVE;
  return {
      arch == pb::ABS_FNN || arch == pb::REL_FNN
          ? FnnModel(l.actor, scaling)
          : TransformerModel(l.actor, arch != pb::ABS_TRANSFORMER, additive, arch == pb::REL_GRU,
                             l.actor.meta.config.learner().networks() == pb::LearnerConfig::ATCENV),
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
    const bool tokens =
        nets::ViewOf(l.actor.meta.config.learner().architecture()) == sim::ObsView::kRelTokens;
    WriteFileAtomic(check, tokens ? CheckRecordTokens(l, check_rows) : CheckRecord(l, check_rows));
    wrote += check + "\n";
  }
  return wrote;
}

}  // namespace skysep::exporter
