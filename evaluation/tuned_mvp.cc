#include "evaluation/tuned_mvp.h"

#include <cmath>
#include <optional>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/sim/reference_policies.h"

namespace skysep::evaluation {

namespace {
constexpr const char* kTunedHeader = "aircraft,area_km2,policy,los_per_aircraft_hour,episodes,seed";

// A field as shown in an error: at most 40 characters, printable ASCII.
std::string Clip(const std::string& field) {
  std::string out;
  for (const char c : field.substr(0, 40)) out += c >= 32 && c < 127 ? c : '?';
  return field.size() > 40 ? out + "..." : out;
}
}  // namespace

std::string TunedMvpCsv(const std::vector<TunedMvp>& rows) {
  std::string csv = std::string(kTunedHeader) + "\n";
  for (const TunedMvp& r : rows) {
    csv += fmt::format("{},{:.6g},{},{:.8g},{},{}\n", r.aircraft, r.area_km2, r.policy,
                       r.los_per_aircraft_hour, r.episodes, r.seed);
  }
  return csv;
}

std::vector<TunedMvp> ReadTunedMvpCsv(const std::string& path) {
  return ParseTunedMvpCsv(ReadBoundedFile(path, "--tuned-mvp '" + path + "'", 1 << 20), path);
}

std::vector<TunedMvp> ParseTunedMvpCsv(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::string line;
  int number = 0;
  const auto bad = [&](const std::string& why) {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("--tuned-mvp '{}': line {}: {}", path, number, why));
  };
  std::vector<TunedMvp> rows;
  std::set<int> seen;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1) {
      if (line != kTunedHeader) {
        throw bad(
            fmt::format("the header must be '{}' (skysep tune-mvp's tuned.csv)", kTunedHeader));
      }
      continue;
    }
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) f.push_back(cell);
    if (f.size() != 6) throw bad(fmt::format("{} fields, not 6", f.size()));
    TunedMvp r;
    // Each field whole: a number with trailing text, a sign on the seed, NaN or infinity is
    // refused by name.
    const auto real = [&](const std::string& field, const char* name, double lo) {
      size_t used = 0;
      double v = 0;
      try {
        v = std::stod(field, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != field.size() || !std::isfinite(v) || v < lo) {
        throw bad(fmt::format("{} = '{}': must be a finite number >= {:g}", name, Clip(field), lo));
      }
      return v;
    };
    const auto whole = [&](const std::string& field, const char* name, double lo, double hi) {
      const bool digits = !field.empty() && field.size() <= 20 &&
                          field.find_first_not_of("0123456789") == std::string::npos;
      const double v = digits ? std::stod(field) : -1;
      if (!digits || v < lo || v > hi) {
        throw bad(fmt::format("{} = '{}': must be a whole number in [{:g}, {:g}]", name,
                              Clip(field), lo, hi));
      }
      return field;
    };
    r.aircraft = std::stoi(whole(f[0], "aircraft", 2, 100000));
    r.area_km2 = real(f[1], "area_km2", 0);
    r.los_per_aircraft_hour = real(f[3], "los_per_aircraft_hour", 0);
    r.episodes = std::stoi(whole(f[4], "episodes", 1, 1e8));
    r.seed = std::stoull(whole(f[5], "seed", 0, 1.8e19));
    r.policy = f[2];
    std::optional<sim::MvpOptions> mvp;
    try {
      mvp = sim::ParseMvpName(r.policy);
    } catch (const Error& e) {
      throw bad(fmt::format("policy '{}': {}", Clip(r.policy), e.what()));
    }
    if (!mvp) throw bad(fmt::format("policy '{}' is not an MVP name", Clip(r.policy)));
    if (!seen.insert(r.aircraft).second) {
      throw bad(fmt::format("aircraft {} appears twice", r.aircraft));
    }
    rows.push_back(r);
  }
  if (rows.empty()) {
    throw Error(ErrorCode::kInvalidArgument, fmt::format("--tuned-mvp '{}': no rows", path));
  }
  return rows;
}

const TunedMvp& TunedFor(const std::vector<TunedMvp>& rows, int n, const std::string& path) {
  std::string counts;
  for (const TunedMvp& r : rows) {
    if (r.aircraft == n) return r;
    counts += (counts.empty() ? "" : ", ") + std::to_string(r.aircraft);
  }
  throw Error(ErrorCode::kInvalidArgument,
              fmt::format("--tuned-mvp '{}' has no MVP tuned for {} aircraft (it has {}): run "
                          "skysep tune-mvp --aircraft {} first",
                          path, n, counts, n));
}

void RefuseValidationScenarios(const TunedMvp& tuned, uint64_t seed, const std::string& path) {
  if (tuned.seed != seed) return;
  throw Error(ErrorCode::kInvalidArgument,
              fmt::format("--seed {}: the MVP for {} aircraft in '{}' was tuned on these "
                          "scenarios (seed {}); compare on scenarios it was not chosen on: "
                          "--seed 1000 (the held-out set)",
                          seed, tuned.aircraft, path, tuned.seed));
}

}  // namespace skysep::evaluation
