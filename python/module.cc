// skysep._core: the C++ engine, the policies and skysep's errors as a Python extension
// (pybind11). The Python layer (python/skysep/*.py) builds the PettingZoo and vector APIs on it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/error.h"
#include "common/sim/metrics.h"
#include "common/sim/geometry.h"
#include "common/sim/params.h"
#include "common/sim/render.h"
#include "python/engine.h"
#include "python/policies.h"
#include "python/trained_policy.h"

namespace py = pybind11;

namespace skysep::python {
namespace {

template <class T>
using Array = py::array_t<T, py::array::c_style | py::array::forcecast>;

// The config of an engine: defaults, then each "env.field=value" in order. Another section is
// refused: the environment reads only env.*.
pb::Config EnvConfigFrom(const std::vector<std::string>& overrides) {
  pb::Config c = DefaultConfig();
  for (const std::string& o : overrides) {
    if (o.rfind("env.", 0) != 0) {
      throw Error(ErrorCode::kInvalidArgument,
                  "set: '" + o.substr(0, o.find('=')) +
                      "': the environment reads only env.* fields (see `skysep config`)");
    }
    ApplyOverride(&c, o);
  }
  return c;
}

py::dict MetricsDict(const sim::EpisodeMetrics& e) {
  py::dict d;
  d["aircraft"] = e.steps > 0 ? e.safety.agent_steps / e.steps : 0;
  d["steps"] = e.steps;
  for (const sim::EpisodeMeasure& m : sim::EpisodeMeasures()) d[m.key] = m.of(e);
  d["los_events"] = e.safety.los_events;
  d["min_separation_m"] = e.safety.min_separation_m;
  return d;
}

void CheckEnv(const VectorEngine& engine, int e) {
  if (e < 0 || e >= engine.num_envs()) {
    throw Error(ErrorCode::kInvalidArgument, "env index " + std::to_string(e) +
                                                 ": must be in [0, " +
                                                 std::to_string(engine.num_envs()) + ")");
  }
}

py::array_t<float> Observations(VectorEngine& engine) {
  py::array_t<float> obs({engine.num_envs(), engine.max_aircraft(), engine.obs_width()});
  float* p = obs.mutable_data();
  {
    py::gil_scoped_release release;
    engine.WriteObservations(p);
  }
  return obs;
}

py::tuple Step(VectorEngine& engine, const py::array& given) {
  const int E = engine.num_envs(), M = engine.max_aircraft();
  if (given.ndim() != 3 || given.shape(0) != E || given.shape(1) != M || given.shape(2) != 2) {
    std::string shape = "(";
    for (py::ssize_t k = 0; k < given.ndim(); ++k)
      shape += (k ? ", " : "") + std::to_string(given.shape(k));
    shape += given.ndim() == 1 ? ",)" : ")";
    throw Error(ErrorCode::kInvalidArgument,
                "actions of shape " + shape + ": must be (num_envs, max_aircraft, 2) = (" +
                    std::to_string(E) + ", " + std::to_string(M) + ", 2)");
  }
  if (given.dtype().kind() != 'f' && given.dtype().kind() != 'i' && given.dtype().kind() != 'u') {
    throw Error(ErrorCode::kInvalidArgument,
                "actions of dtype " + std::string(py::str(given.dtype())) + ": must be numbers");
  }
  const Array<double> actions = Array<double>::ensure(given);  // no copy for float64 C order
  py::array_t<float> obs({E, M, engine.obs_width()}), rewards({E, M}), nearest({E, M}),
      drift({E, M});
  py::array_t<bool> intrusion({E, M}), done({E});
  StepArrays out;
  out.rewards = rewards.mutable_data();
  out.nearest_m = nearest.mutable_data();
  out.drift_deg = drift.mutable_data();
  out.intrusion = reinterpret_cast<uint8_t*>(intrusion.mutable_data());
  out.done = reinterpret_cast<uint8_t*>(done.mutable_data());
  out.obs = obs.mutable_data();
  const double* a = actions.data();
  {
    py::gil_scoped_release release;
    engine.Step(a, out);
  }
  return py::make_tuple(obs, rewards, intrusion, nearest, drift, done);
}

py::array_t<double> Act(BatchPolicy& policy, VectorEngine& engine) {
  py::array_t<double> actions({engine.num_envs(), engine.max_aircraft(), 2});
  double* p = actions.mutable_data();
  {
    py::gil_scoped_release release;
    policy.Act(engine, p);
  }
  return actions;
}

}  // namespace
}  // namespace skysep::python

PYBIND11_MODULE(_core, m) {
  using namespace skysep;
  using namespace skysep::python;
  m.doc() = "skysep's C++ engine (use the skysep package, not this module)";

  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  static py::exception<Error> corrupt(m, "CorruptError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      switch (e.code()) {
        case ErrorCode::kNotFound:
          PyErr_SetString(PyExc_FileNotFoundError, e.what());
          return;
        case ErrorCode::kIo:
          PyErr_SetString(PyExc_OSError, e.what());
          return;
        case ErrorCode::kCorrupt:
        case ErrorCode::kParse:
          PyErr_SetString(corrupt.ptr(), e.what());
          return;
        default:
          PyErr_SetString(error.ptr(), e.what());
          return;
      }
    }
  });

  m.def(
      "measure_keys",
      [] {
        std::vector<std::string> keys;
        for (const sim::EpisodeMeasure& k : sim::EpisodeMeasures()) keys.emplace_back(k.key);
        return keys;
      },
      "The per-episode measures of `skysep eval`, in its order");

  py::class_<VectorEngine>(m, "Engine")
      .def(py::init([](const std::vector<std::string>& overrides, const std::string& observation,
                       int num_envs, int num_threads) {
             return std::make_unique<VectorEngine>(
                 EnvConfigFrom(overrides), ParseObservation(observation), num_envs, num_threads);
           }),
           py::arg("overrides"), py::arg("observation"), py::arg("num_envs") = 1,
           py::arg("num_threads") = 1)
      .def_property_readonly("num_envs", &VectorEngine::num_envs)
      .def_property_readonly("max_aircraft", &VectorEngine::max_aircraft)
      .def_property_readonly("min_aircraft",
                             [](const VectorEngine& e) { return e.params().min_aircraft(); })
      .def_property_readonly("obs_width", &VectorEngine::obs_width)
      .def_property_readonly("observation",
                             [](const VectorEngine& e) { return ObservationName(e.observation()); })
      .def_property_readonly("tokens",
                             [](const VectorEngine& e) { return IsTokens(e.observation()); })
      .def_property_readonly(
          "profile", [](const VectorEngine& e) { return sim::ProfileName(e.params().profile); })
      .def_property_readonly("episode_steps",
                             [](const VectorEngine& e) { return e.params().episode_steps; })
      .def_property_readonly("dt_s", [](const VectorEngine& e) { return e.params().dt_s; })
      .def_property_readonly("action_limits",
                             [](const VectorEngine& e) {
                               const sim::EnvParams& p = e.params();
                               py::dict d;
                               d["max_heading_change_rad"] = p.max_heading_change_rad;
                               d["max_speed_change_mps"] = p.max_speed_change_mps;
                               d["min_speed_mps"] = p.min_speed_mps;
                               d["max_speed_mps"] = p.max_speed_mps;
                               d["dt_s"] = p.dt_s;
                               return d;
                             })
      .def_property_readonly("separation_m",
                             [](const VectorEngine& e) { return e.params().separation_m; })
      .def_property_readonly("num_threads", [](VectorEngine& e) { return e.pool().threads(); })
      .def_property_readonly("feature_names", &VectorEngine::feature_names)
      .def_property_readonly("config_text",
                             [](const VectorEngine& e) { return ConfigToText(e.config()); })
      .def("set_record_trajectories", &VectorEngine::set_record_trajectories, py::arg("on"),
           "Keep each episode's scenes so that render_rgb draws the trajectories so far")
      .def(
          "normalization",
          [](const VectorEngine& e) {
            std::vector<float> mean, std;
            e.Normalization(&mean, &std);
            return py::make_tuple(py::array_t<float>(mean.size(), mean.data()),
                                  py::array_t<float>(std.size(), std.data()));
          },
          "(mean, std) per observation column: published = (raw - mean) / std")
      .def("seed", &VectorEngine::Seed, py::arg("seed"))
      .def("reset_all", &VectorEngine::ResetAll, py::call_guard<py::gil_scoped_release>())
      .def("reset_env",
           [](VectorEngine& e, int k) {
             CheckEnv(e, k);
             e.ResetEnv(k);
           })
      .def(
          "reset_env_to",
          [](VectorEngine& e, int k, const py::dict& scene) {
            CheckEnv(e, k);
            static const char* kKeys[] = {"x_m",       "y_m",        "track_rad",
                                          "speed_mps", "target_x_m", "target_y_m"};
            for (const auto& item : scene) {
              const std::string key = py::str(item.first);
              if (std::find_if(std::begin(kKeys), std::end(kKeys),
                               [&](const char* k2) { return key == k2; }) == std::end(kKeys)) {
                throw Error(ErrorCode::kInvalidArgument,
                            "scene: unknown key '" + key +
                                "' (x_m, y_m, track_rad, speed_mps, target_x_m, target_y_m)");
              }
            }
            std::vector<py::array_t<double, py::array::c_style | py::array::forcecast>> cols;
            for (const char* key : kKeys) {
              if (!scene.contains(key)) {
                throw Error(ErrorCode::kInvalidArgument, std::string("scene: no '") + key + "'");
              }
              cols.emplace_back(scene[key]);
              if (cols.back().ndim() != 1 || cols.back().shape(0) != cols[0].shape(0)) {
                throw Error(ErrorCode::kInvalidArgument,
                            std::string("scene['") + key + "'] has " +
                                std::to_string(cols.back().ndim()) + " dimension(s) and " +
                                std::to_string(cols.back().size()) +
                                " values: every entry must be a 1-D array of one value per "
                                "aircraft (" +
                                std::to_string(cols[0].shape(0)) + " in scene['x_m'])");
              }
            }
            const int n = static_cast<int>(cols[0].shape(0));
            sim::Scene s;
            s.Resize(n);
            Eigen::ArrayXd* fields[] = {&s.x, &s.y, &s.track, &s.speed, &s.target_x, &s.target_y};
            for (size_t c = 0; c < cols.size(); ++c) {
              std::copy(cols[c].data(), cols[c].data() + n, fields[c]->data());
            }
            std::vector<sim::Vec2> points;
            for (int i = 0; i < n; ++i) points.push_back({s.x[i], s.y[i]});
            s.airspace = sim::ConvexHull(points);
            e.ResetEnvTo(k, s);
          },
          py::arg("env"), py::arg("scene"),
          "Starts env k's episode from a scene dict (the keys of scene())")
      .def(
          "reset_envs",
          [](VectorEngine& e, const py::array_t<bool>& which, py::array_t<float>& obs) {
            const int E = e.num_envs(), M = e.max_aircraft(), W = e.obs_width();
            if (which.ndim() != 1 || which.shape(0) != E) {
              throw Error(ErrorCode::kInvalidArgument,
                          "reset_envs: the mask must be (num_envs,) bool");
            }
            if (obs.ndim() != 3 || obs.shape(0) != E || obs.shape(1) != M || obs.shape(2) != W ||
                !(obs.flags() & py::array::c_style) || !obs.writeable()) {
              throw Error(ErrorCode::kInvalidArgument,
                          "reset_envs: obs must be a writable C-ordered float32 (num_envs, "
                          "max_aircraft, obs_width) array");
            }
            const auto* mask = reinterpret_cast<const uint8_t*>(which.data());
            float* p = obs.mutable_data();
            py::gil_scoped_release release;
            e.ResetEnvs(mask, p);
          },
          py::arg("mask"), py::arg("obs"),
          "Resets the masked envs, writing their observations into obs in place")
      .def("observations", &Observations)
      .def("active",
           [](const VectorEngine& e) {
             py::array_t<bool> a({e.num_envs(), e.max_aircraft()});
             e.WriteActive(reinterpret_cast<uint8_t*>(a.mutable_data()));
             return a;
           })
      .def("agent_tokens",
           [](const VectorEngine& e, int k) {
             CheckEnv(e, k);
             if (!IsTokens(e.observation())) {
               throw Error(ErrorCode::kInvalidArgument,
                           "agent_tokens: needs a transformer observation");
             }
             const int m = e.max_aircraft();
             py::array_t<float> tokens({m, m, e.obs_width()});
             py::array_t<bool> mask({m, m});
             e.WriteAgentTokens(k, tokens.mutable_data(),
                                reinterpret_cast<uint8_t*>(mask.mutable_data()));
             return py::make_tuple(tokens, mask);
           })
      .def("step", &Step, py::arg("actions"))
      .def("num_aircraft",
           [](const VectorEngine& e, int k) {
             CheckEnv(e, k);
             return e.num_aircraft(k);
           })
      .def("done",
           [](const VectorEngine& e, int k) {
             CheckEnv(e, k);
             return e.done(k);
           })
      .def("step_index",
           [](const VectorEngine& e, int k) {
             CheckEnv(e, k);
             return e.step_index(k);
           })
      .def("episode_index",
           [](const VectorEngine& e, int k) {
             CheckEnv(e, k);
             return e.episode_index(k);
           })
      .def("episode_metrics",
           [](const VectorEngine& e, int k) {
             CheckEnv(e, k);
             return MetricsDict(e.episode_metrics(k));
           })
      .def("scene",
           [](const VectorEngine& e, int k) {
             CheckEnv(e, k);
             if (e.episode_index(k) == 0) {
               throw Error(ErrorCode::kInvalidArgument,
                           "the environment has no scenario yet: call reset() first");
             }
             const sim::Scene& s = e.env(k).scene();
             const auto col = [](const Eigen::ArrayXd& v) {
               return py::array_t<double>(v.size(), v.data());
             };
             py::dict d;
             d["x_m"] = col(s.x);
             d["y_m"] = col(s.y);
             d["track_rad"] = col(s.track);
             d["speed_mps"] = col(s.speed);
             d["target_x_m"] = col(s.target_x);
             d["target_y_m"] = col(s.target_y);
             return d;
           })
      .def(
          "render_rgb",
          [](const VectorEngine& e, int k, int size, const std::string& title) {
            CheckEnv(e, k);
            if (e.episode_index(k) == 0) {
              throw Error(ErrorCode::kInvalidArgument,
                          "the environment has no scenario yet: call reset() first");
            }
            sim::RenderOptions o;
            o.size_px = size;
            o.title = title;
            const std::vector<uint8_t> rgb =
                sim::RenderSceneRgb(e.params(), e.env(k).scene(), e.trajectory(k), o);
            py::array_t<uint8_t> img({size, size, 3});
            std::copy(rgb.begin(), rgb.end(), img.mutable_data());
            return img;
          },
          py::arg("env"), py::arg("size") = 600, py::arg("title") = "");

  py::class_<BatchPolicy>(m, "BatchPolicy")
      .def("act", &Act, py::arg("engine"),
           "Actions (num_envs, max_aircraft, 2) for the engine's current scenes");
  py::class_<ReferenceBatchPolicy, BatchPolicy>(m, "ReferencePolicy")
      .def(py::init<const std::string&, uint64_t>(), py::arg("name"), py::arg("seed") = 0)
      .def_property_readonly("name", &ReferenceBatchPolicy::name);
  py::class_<ShieldBatchPolicy, BatchPolicy>(m, "ShieldPolicy")
      .def(py::init<BatchPolicy*, const std::string&, double>(), py::arg("inner"), py::arg("mvp"),
           py::arg("horizon_s"), py::keep_alive<1, 2>())
      .def_property_readonly("overridden", &ShieldBatchPolicy::overridden)
      .def_property_readonly("decisions", &ShieldBatchPolicy::decisions);
  m.def(
      "load_trained",
      [](const std::string& path, bool deterministic, uint64_t seed) {
        return LoadTrainedPolicy(path, deterministic, seed);
      },
      py::arg("path"), py::arg("deterministic") = true, py::arg("seed") = 0);
  m.def("trained_info", [](const BatchPolicy& p) -> py::object {
    const TrainedPolicyInfo* t = AsTrained(p);
    if (!t) return py::none();
    py::dict d;
    d["path"] = t->path();
    d["architecture"] = t->architecture();
    d["networks"] = t->networks();
    d["algorithm"] = t->algorithm();
    d["profile"] = sim::ProfileName(t->config().env().profile());
    d["trained_aircraft"] = t->config().env().num_aircraft();
    d["episodes"] = t->episodes();
    d["updates"] = t->updates();
    d["deterministic"] = t->deterministic();
    d["config_text"] = ConfigToText(t->config());
    return d;
  });
}
