#include "cli/validate.h"

#include "actor/actor_config.h"
#include "common/sim/params.h"
#include "learner/learner_config.h"
#include "replay/replay_config.h"

namespace skysep::cli {

void ValidateConfig(const pb::Config& c, ConfigScope scope) {
  ConfigErrors errors;
  RequireFiniteNumbers(c, &errors);
  ValidateRunConfig(c.run(), &errors);
  ValidateRuntimeConfig(c.runtime(), &errors);
  sim::ValidateEnvConfig(c.env(), &errors);
  if (scope == ConfigScope::kSimulation) {
    errors.ThrowIfAny();
    return;
  }
  actor::ValidateActorConfig(c.actor(), &errors);
  replay::ValidateReplayConfig(c.replay(), &errors);
  learner::ValidateLearnerConfig(c.learner(), &errors);
  ValidateTransportConfig(c.transport(), &errors);

  // One batch must fit in the buffer and be available once sampling starts.
  const int64_t rows_per_unit =
      c.learner().batch_mode() == pb::JOINT_STEPS ? c.env().num_aircraft() : 1;
  const int64_t batch_transitions = int64_t{c.learner().batch_size()} * rows_per_unit;
  const std::string batch_desc =
      fmt::format("learner.batch_size ({}) x {} agent transitions = {}", c.learner().batch_size(),
                  rows_per_unit, batch_transitions);
  errors.Require(c.replay().capacity_transitions() >= batch_transitions,
                 "replay.capacity_transitions", c.replay().capacity_transitions(),
                 "must be >= " + batch_desc);
  errors.Require(c.replay().min_size_transitions() >= batch_transitions,
                 "replay.min_size_transitions", c.replay().min_size_transitions(),
                 "must be >= " + batch_desc);
  // With a rate limit, the allowed drift must hold a whole batch and one actor step of every
  // env, or neither side could ever proceed.
  if (replay::EffectiveSamplesPerInsert(c) > 0) {
    const double step =
        replay::EffectiveSamplesPerInsert(c) * c.actor().num_envs() * c.env().num_aircraft();
    const double need = std::max(static_cast<double>(batch_transitions), step);
    errors.Require(c.replay().error_buffer() >= need, "replay.error_buffer",
                   c.replay().error_buffer(),
                   fmt::format("must be >= {} (one batch, and samples_per_insert x one actor step "
                               "of actor.num_envs envs)",
                               need));
  }
  errors.ThrowIfAny();
}

pb::Config BuildConfig(const std::string& file, const std::vector<std::string>& overrides,
                       const pb::Config* base) {
  pb::Config config = base ? *base : DefaultConfig();
  if (!file.empty()) config.MergeFrom(LoadConfigFile(file, /*with_defaults=*/false));
  for (const auto& o : overrides) ApplyOverride(&config, o);
  sim::FillProfileDefaults(config.mutable_env());
  return config;
}

}  // namespace skysep::cli
