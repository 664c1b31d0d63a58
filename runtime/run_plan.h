// What a run's processes derive from its config, derived once (PlanRun): where the run's files
// are, the env's resolved parameters, the limits every message is checked against, the
// replay's rate and the sizes of its messages. The process commands and the in-process
// trainer hand these to the components instead of each re-deriving them from the config.
// Seeds are named in common/seeds.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/sim/params.h"
#include "common/wire_checks.h"
#include "proto/config.pb.h"

namespace skysep::runtime {

// The files of a run, all in its directory.
struct RunPaths {
  std::string dir;         // run.out_dir/run.run_id (or the directory given)
  std::string checkpoint;  // the learner's checkpoint (learner::kCheckpointFile)
  std::string table;       // the replay's saved table (replay::kTableFile)
  std::string ledgers;     // earlier sessions' ledgers of a resumed run
  // `dir`/NAME.
  std::string File(const std::string& name) const { return dir + "/" + name; }
};
RunPaths RunPathsIn(const std::string& dir);
// The files of the run `c` describes: in run.out_dir/run.run_id.
RunPaths RunPathsOf(const pb::Config& c);

struct RunPlan {
  RunPaths paths;
  sim::EnvParams env;      // env, resolved (sim::ResolveEnvParams)
  wire::RunLimits limits;  // what every message of the run is checked against
  // The replay process's samples per insert: replay.samples_per_insert, -1 resolved
  // (replay::EffectiveSamplesPerInsert). The in-process trainer runs unthrottled (0).
  double samples_per_insert = 0;
  // Transitions in one step message: actor.num_envs envs of env.num_aircraft aircraft.
  int64_t step_transitions = 0;
  // The largest DDS sample of the run: a sampled batch of learner.batch_size transitions with
  // room to spare, or dds::kDefaultMaxSampleBytes, whichever is larger.
  size_t max_sample_bytes = 0;
};

// The plan of the run `c` describes (a validated config), in run.out_dir/run.run_id.
RunPlan PlanRun(const pb::Config& c);
// The same, with the run's files in `run_dir`.
RunPlan PlanRun(const pb::Config& c, const std::string& run_dir);

}  // namespace skysep::runtime
