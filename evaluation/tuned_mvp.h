// tune-mvp's tuned.csv: the MVP chosen on a validation set for each aircraft count, which
// frontier and sweep --tuned-mvp read. Torch-free (the fuzz target reads it).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace skysep::evaluation {

// The label of the MVP tuned per count in sweeps.
inline constexpr const char* kTunedMvpLabel = "tuned MVP";

// One row of tuned.csv: the MVP chosen on a validation set for one aircraft count.
struct TunedMvp {
  int aircraft = 0;
  double area_km2 = 0;
  std::string policy;  // an MVP name, "mvp:3600:1.15"
  double los_per_aircraft_hour = 0;
  int episodes = 0;
  uint64_t seed = 0;
};
std::string TunedMvpCsv(const std::vector<TunedMvp>& rows);
// tuned.csv's text; throws Error(kInvalidArgument) naming `path`, the line and the field for a
// bad one (an unknown header, a policy that is not an MVP name, an aircraft count twice).
std::vector<TunedMvp> ParseTunedMvpCsv(const std::string& text, const std::string& path);
// ParseTunedMvpCsv of the file (a regular file of at most 1 MB); Error(kNotFound) when missing.
std::vector<TunedMvp> ReadTunedMvpCsv(const std::string& path);
// The row for `n`; throws Error(kInvalidArgument) naming `path` and the counts it holds.
const TunedMvp& TunedFor(const std::vector<TunedMvp>& rows, int n, const std::string& path);

// Throws Error(kInvalidArgument) when `seed` is the validation seed `tuned` was chosen on: an
// MVP compared on its own validation set would look better than it is.
void RefuseValidationScenarios(const TunedMvp& tuned, uint64_t seed, const std::string& path);

}  // namespace skysep::evaluation
