#include "common/sim/reference_policies.h"

#include <algorithm>
#include <cmath>
#include <exception>

#include <fmt/format.h>

#include "common/error.h"
#include "common/sim/mvp.h"
#include "common/sim/mvp_bluesky.h"

namespace skysep::sim {

void NoDriftPolicy::Act(const Scene&, const Kinematics&, std::span<double> actions) {
  std::fill(actions.begin(), actions.end(), 0.0);
}

void RandomPolicy::Act(const Scene&, const Kinematics&, std::span<double> actions) {
  for (double& a : actions) a = stddev_ * rng_.Normal();
}

namespace {

// A positive finite number, all of `text`; NaN otherwise.
double Number(const std::string& text) {
  size_t used = 0;
  double v = std::nan("");
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    return std::nan("");
  }
  return used == text.size() && !text.empty() && std::isfinite(v) && v > 0 ? v : std::nan("");
}

}  // namespace

std::optional<MvpOptions> ParseMvpName(const std::string& name) {
  if (name == "mvp") return MvpOptions{};
  if (name.rfind("mvp:", 0) != 0) return std::nullopt;
  if (name == "mvp:bluesky" || name == "mvp:bluesky-params") {
    MvpOptions o;
    o.lookahead_s = 300.0;       // asas_dtlookahead
    o.margin = 1.0;              // detection at the protected zone itself
    o.resolution_margin = 1.01;  // asas_marh
    return o;
  }
  const std::string rest = name.substr(4);
  const size_t colon = rest.find(':');
  MvpOptions o;
  o.lookahead_s = Number(rest.substr(0, colon));
  if (std::isnan(o.lookahead_s) || o.lookahead_s > 1e6) {
    throw Error(ErrorCode::kInvalidArgument,
                "--policy = '" + name +
                    "': the MVP look-ahead must be a number of seconds in "
                    "(0, 1e6], as in mvp:300 (or mvp:SECONDS:MARGIN, mvp:bluesky, "
                    "mvp:bluesky-params)");
  }
  if (colon != std::string::npos) {
    const double m = Number(rest.substr(colon + 1));
    if (std::isnan(m) || m < 1.0 || m > 3.0) {
      throw Error(ErrorCode::kInvalidArgument,
                  "--policy = '" + name +
                      "': the MVP margin must be a number in [1, 3], as in "
                      "mvp:300:1.1 (the separation it detects and resolves to, x S)");
    }
    o.margin = m;
    o.resolution_margin = m;
  }
  return o;
}

bool IsReferencePolicy(const std::string& name) {
  return name == "no-drift" || name == "random" || name == "mvp" || name.rfind("mvp:", 0) == 0;
}

std::unique_ptr<Policy> MakeReferencePolicy(const std::string& name, uint64_t seed,
                                            const EnvParams& params) {
  if (name == "no-drift") return std::make_unique<NoDriftPolicy>();
  if (name == "random") return std::make_unique<RandomPolicy>(seed);
  if (const std::optional<MvpOptions> o = ParseMvpName(name)) {
    if (name == "mvp:bluesky") {
      return std::make_unique<BlueSkyMvpPolicy>(
          params, BlueSkyMvpOptions{o->lookahead_s, o->resolution_margin});
    }
    return std::make_unique<MvpPolicy>(params, *o);
  }
  throw Error(ErrorCode::kInvalidArgument,
              "--policy = '" + name +
                  "': must be no-drift, random, mvp, mvp:SECONDS, "
                  "mvp:SECONDS:MARGIN, mvp:bluesky, mvp:bluesky-params or "
                  "checkpoint:DIR");
}

}  // namespace skysep::sim
