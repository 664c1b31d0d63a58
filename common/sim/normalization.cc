#include "common/sim/normalization.h"

#include <cmath>
#include <limits>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <google/protobuf/text_format.h>

#include "common/config.h"
#include "common/error.h"
#include "common/sim/normstats_builtin.h"

namespace skysep::sim {

void ColumnScaling::Apply(std::span<float> rows) const {
  const size_t w = mean.size();
  for (size_t r = 0; r + w <= rows.size(); r += w) {
    for (size_t c = 0; c < w; ++c) rows[r + c] = (rows[r + c] - mean[c]) * inv_std[c];
  }
}

Normalizer::Normalizer(const pb::NormStats& stats, const EnvParams& params,
                       const std::string& source)
    : stats_(stats) {
  const auto corrupt = [&](const std::string& why) {
    throw Error(ErrorCode::kCorrupt, "normalisation statistics '" + source + "': " + why);
  };
  if (stats.version() != kNormStatsVersion) {
    corrupt(fmt::format("version = {}: this build reads version {}", stats.version(),
                        kNormStatsVersion));
  }
  if (stats.profile() != params.profile) {
    corrupt(fmt::format("made for profile {}, but the run uses profile {}",
                        ProfileName(stats.profile()), ProfileName(params.profile)));
  }
  for (ObsView view : kAllObsViews) {
    const std::string name = ObsViewName(view);
    const pb::ViewStats* vs = nullptr;
    for (const auto& v : stats.views()) {
      if (v.view() == name) vs = &v;
    }
    if (vs == nullptr) corrupt("view '" + name + "' is missing");
    const int width = ObsWidth(view, params);
    if (vs->mean_size() != width || vs->std_size() != width) {
      corrupt(fmt::format("view '{}' has {} means and {} stds: must have {} each", name,
                          vs->mean_size(), vs->std_size(), width));
    }
    ColumnScaling& s = scaling_[static_cast<int>(view)];
    for (int c = 0; c < width; ++c) {
      const double m = vs->mean(c);
      const double sd = vs->std(c);
      // Observations are scaled in float32: the mean, the std and 1/std must be finite floats.
      const float mf = static_cast<float>(m), sf = static_cast<float>(sd);
      if (!std::isfinite(mf)) {
        corrupt(fmt::format("{}.mean[{}] = {}: must be a finite float (|x| <= {:.3g})", name, c, m,
                            std::numeric_limits<float>::max()));
      }
      if (!std::isfinite(sf) || !(sf > 0) || !std::isfinite(1.0f / sf)) {
        corrupt(fmt::format("{}.std[{}] = {}: must be a float in [{:.3g}, {:.3g}]", name, c, sd,
                            1.0f / std::numeric_limits<float>::max(),
                            std::numeric_limits<float>::max()));
      }
      s.mean.push_back(static_cast<float>(m));
      s.inv_std.push_back(static_cast<float>(1.0 / sd));
    }
  }
}

pb::NormStats BuiltinNormStats(pb::Profile profile) {
  const char* text = profile == pb::ATCENV ? kNormStatsAtcenv : kNormStatsPaper;
  pb::NormStats stats;
  SKYSEP_CHECK(google::protobuf::TextFormat::ParseFromString(text, &stats),
               "built-in normalisation statistics do not parse");
  return stats;
}

pb::NormStats ReadNormStatsFile(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw Error(ErrorCode::kNotFound, "normalisation statistics '" + path + "': cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  pb::NormStats stats;
  if (!google::protobuf::TextFormat::ParseFromString(ss.str(), &stats)) {
    throw Error(ErrorCode::kParse, "normalisation statistics '" + path +
                                       "': not a NormStats text file (proto/normstats.proto)");
  }
  return stats;
}

void WriteNormStatsFile(const pb::NormStats& stats, const std::string& path) {
  std::string text;
  google::protobuf::TextFormat::PrintToString(stats, &text);
  std::ofstream out(path, std::ios::trunc);
  out << "# skysep observation normalisation statistics (proto/normstats.proto)\n" << text;
  out.flush();
  if (!out) throw Error(ErrorCode::kIo, "cannot write '" + path + "'");
}

Normalizer LoadNormalizer(const pb::EnvConfig& env, const EnvParams& params) {
  if (env.normstats_file().empty()) {
    return Normalizer(BuiltinNormStats(params.profile), params,
                      std::string("built-in ") + ProfileName(params.profile));
  }
  return Normalizer(ReadNormStatsFile(env.normstats_file()), params, env.normstats_file());
}

NormStatsEstimator::NormStatsEstimator(const EnvParams& params) : params_(params) {
  for (ObsView view : kAllObsViews) {
    const size_t w = static_cast<size_t>(ObsWidth(view, params));
    Moments& m = moments_[static_cast<int>(view)];
    m.count.assign(w, 0);
    m.mean.assign(w, 0);
    m.m2.assign(w, 0);
  }
}

void NormStatsEstimator::Add(const Scene& scene, const Kinematics& kin) {
  const int n = scene.num_aircraft();
  for (ObsView view : kAllObsViews) {
    const int w = ObsWidth(view, params_);
    buffer_.resize(static_cast<size_t>(n * w));
    BuildObservation(view, params_, scene, kin, buffer_);
    Moments& m = moments_[static_cast<int>(view)];
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < w; ++c) {
        const double x = buffer_[static_cast<size_t>(r * w + c)];
        const double cnt = ++m.count[c];
        const double d = x - m.mean[c];
        m.mean[c] += d / cnt;
        m.m2[c] += d * (x - m.mean[c]);
      }
    }
  }
}

pb::NormStats NormStatsEstimator::Finish(int64_t steps, uint64_t seed) const {
  pb::NormStats out;
  out.set_version(kNormStatsVersion);
  out.set_profile(params_.profile);
  out.set_num_aircraft(params_.num_aircraft);
  out.set_steps(steps);
  out.set_seed(seed);
  out.set_method(
      "per-element mean and population std over every aircraft row of every step, random policy");
  for (ObsView view : kAllObsViews) {
    const Moments& m = moments_[static_cast<int>(view)];
    pb::ViewStats* vs = out.add_views();
    vs->set_view(ObsViewName(view));
    const auto names = ObsFeatureNames(view, params_);
    for (size_t c = 0; c < m.mean.size(); ++c) {
      const bool raw = view == ObsView::kRelTokens && names[c] == "track";
      const double var = m.count[c] > 0 ? m.m2[c] / m.count[c] : 0;
      vs->add_feature(names[c]);
      vs->add_mean(raw ? 0.0 : m.mean[c]);
      vs->add_std(raw || var <= 0 ? 1.0 : std::sqrt(var));
    }
  }
  return out;
}

}  // namespace skysep::sim
