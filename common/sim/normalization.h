// Observation normalisation: per-column affine maps loaded from NormStats.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "common/sim/observation.h"
#include "common/sim/params.h"
#include "proto/normstats.pb.h"

namespace skysep::sim {

// Per-column (value - mean) / std of one view.
struct ColumnScaling {
  std::vector<float> mean;
  std::vector<float> inv_std;
  // Normalises `rows` (rows x width, row-major) in place.
  void Apply(std::span<float> rows) const;
};

// Every view's scaling for one profile.
class Normalizer {
 public:
  // Checks `stats` against `params` (version, profile, every view present with the right
  // width, finite means, positive finite stds); throws Error(kCorrupt) naming `source` and
  // the offending entry.
  Normalizer(const pb::NormStats& stats, const EnvParams& params, const std::string& source);
  const ColumnScaling& For(ObsView view) const { return scaling_[static_cast<int>(view)]; }
  const pb::NormStats& stats() const { return stats_; }

 private:
  pb::NormStats stats_;
  ColumnScaling scaling_[4];
};

inline constexpr uint32_t kNormStatsVersion = 1;

// The profile's built-in statistics (common/sim/normstats/<profile>.txtpb, compiled in):
// atcenv = the published constants of the authors' code (spec section 6) as the code applies
// them; paper = per-element z-scores estimated with `skysep normstats`.
pb::NormStats BuiltinNormStats(pb::Profile profile);

// env.normstats_file when set, else the built-in statistics.
Normalizer LoadNormalizer(const pb::EnvConfig& env, const EnvParams& params);

// Reads a NormStats text file; throws Error(kNotFound / kParse).
pb::NormStats ReadNormStatsFile(const std::string& path);
void WriteNormStatsFile(const pb::NormStats& stats, const std::string& path);

// Per-element mean and population std of every column of every view, accumulated over rows.
class NormStatsEstimator {
 public:
  explicit NormStatsEstimator(const EnvParams& params);
  // Adds the scene's rows of every view.
  void Add(const Scene& scene, const Kinematics& kin);
  // The statistics so far; rel_tokens' track column keeps mean 0 and std 1 (it is used raw).
  pb::NormStats Finish(int64_t steps, uint64_t seed) const;

 private:
  EnvParams params_;
  std::vector<float> buffer_;
  struct Moments {
    std::vector<double> count, mean, m2;
  };
  Moments moments_[4];
};

}  // namespace skysep::sim
