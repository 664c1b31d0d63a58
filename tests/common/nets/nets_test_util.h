// Helpers for the network tests.
#pragma once

#include <memory>

#include "common/nets/featurize.h"
#include "common/sim/normalization.h"
#include "common/sim/scenario.h"

namespace skysep::nets::testing {

struct NetFixture {
  explicit NetFixture(pb::Architecture a, int n = 20, pb::Profile profile = pb::PAPER,
                      pb::LearnerConfig::Networks networks = pb::LearnerConfig::CLEAN) {
    pb::EnvConfig env;
    env.set_profile(profile);
    env.set_num_aircraft(n);
    if (n > 20) env.set_airspace_area_m2(1e10 * n / 20.0);
    params = sim::ResolveEnvParams(env);
    normalizer = std::make_unique<sim::Normalizer>(sim::LoadNormalizer(env, params));
    featurizer = std::make_unique<Featurizer>(a, params, *normalizer);
    spec = featurizer->Spec(256, networks);
  }
  sim::Scene Scene(uint64_t seed) const {
    sim::Rng rng(seed);
    return sim::GenerateScenario(params, &rng);
  }
  sim::EnvParams params;
  std::unique_ptr<sim::Normalizer> normalizer;
  std::unique_ptr<Featurizer> featurizer;
  NetSpec spec;
};

}  // namespace skysep::nets::testing
