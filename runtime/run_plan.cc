#include "runtime/run_plan.h"

#include <algorithm>

#include "common/dds.h"
#include "common/step_codec.h"
#include "learner/checkpoint_meta.h"
#include "replay/replay_config.h"
#include "replay/table_file.h"

namespace skysep::runtime {

RunPaths RunPathsIn(const std::string& dir) {
  RunPaths p;
  p.dir = dir;
  p.checkpoint = p.File(learner::kCheckpointFile);
  p.table = p.File(replay::kTableFile);
  p.ledgers = p.File("ledgers");
  return p;
}

RunPaths RunPathsOf(const pb::Config& c) {
  return RunPathsIn(c.run().out_dir() + "/" + c.run().run_id());
}

RunPlan PlanRun(const pb::Config& c) { return PlanRun(c, RunPathsOf(c).dir); }

RunPlan PlanRun(const pb::Config& c, const std::string& run_dir) {
  RunPlan plan;
  plan.paths = RunPathsIn(run_dir);
  plan.env = sim::ResolveEnvParams(c.env());
  plan.limits = wire::RunLimitsFor(c);
  plan.samples_per_insert = replay::EffectiveSamplesPerInsert(c);
  plan.step_transitions = int64_t{c.actor().num_envs()} * plan.env.num_aircraft;
  // Two records of every aircraft per transition, each with its state floats and 3 more.
  const size_t per_record = 64 + size_t{4} * (wire::kStateFloats + 3) * plan.env.num_aircraft;
  plan.max_sample_bytes = std::max(dds::kDefaultMaxSampleBytes,
                                   4 * per_record * static_cast<size_t>(c.learner().batch_size()));
  return plan;
}

}  // namespace skysep::runtime
