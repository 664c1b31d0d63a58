#include "common/sim/reference_policies.h"

#include <algorithm>
#include <cmath>
#include <exception>

#include "common/error.h"
#include "common/sim/mvp.h"

namespace skysep::sim {

void NoDriftPolicy::Act(const Scene&, const Kinematics&, std::span<double> actions) {
  std::fill(actions.begin(), actions.end(), 0.0);
}

void RandomPolicy::Act(const Scene&, const Kinematics&, std::span<double> actions) {
  for (double& a : actions) a = stddev_ * rng_.Normal();
}

namespace {

// "mvp" -> 300, "mvp:S" -> S; NaN when `name` is not an MVP name; throws on a bad look-ahead.
double MvpLookahead(const std::string& name) {
  if (name == "mvp") return MvpOptions{}.lookahead_s;
  if (name.rfind("mvp:", 0) != 0) return std::nan("");
  const std::string arg = name.substr(4);
  size_t used = 0;
  double s = 0;
  try {
    s = std::stod(arg, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != arg.size() || arg.empty() || !std::isfinite(s) || s <= 0 || s > 1e6) {
    throw Error(ErrorCode::kInvalidArgument,
                "--policy = '" + name + "': the MVP look-ahead must be a number of seconds in "
                "(0, 1e6], as in mvp:300");
  }
  return s;
}

}  // namespace

bool IsReferencePolicy(const std::string& name) {
  return name == "no-drift" || name == "random" || name == "mvp" || name.rfind("mvp:", 0) == 0;
}

std::unique_ptr<Policy> MakeReferencePolicy(const std::string& name, uint64_t seed,
                                            const EnvParams& params) {
  if (name == "no-drift") return std::make_unique<NoDriftPolicy>();
  if (name == "random") return std::make_unique<RandomPolicy>(seed);
  const double lookahead = MvpLookahead(name);
  if (!std::isnan(lookahead)) {
    MvpOptions o;
    o.lookahead_s = lookahead;
    return std::make_unique<MvpPolicy>(params, o);
  }
  throw Error(ErrorCode::kInvalidArgument,
              "--policy = '" + name + "': must be no-drift, random, mvp, mvp:SECONDS or "
              "checkpoint:DIR");
}

}  // namespace skysep::sim
