// `train --transport dds` and `experiment` over DDS: the run directory and each process's
// command line; runtime/supervisor.h starts and watches the processes.
#include <filesystem>
#include <optional>

#include "cli/commands.h"
#include "common/config.h"
#include "common/dds.h"
#include "common/error.h"
#include "common/run_lock.h"
#include "runtime/processes.h"
#include "runtime/run_plan.h"
#include "runtime/supervisor.h"

namespace skysep::cli {

int TrainOverDds(const pb::Config& config, const CommonOptions& common, int actors, bool resume,
                 bool accept_older_table) {
  runtime::NameProcess("train");
  const runtime::RunPaths run = runtime::RunPathsOf(config);
  // Refused before anything is written when another trainer holds the run (its learner keeps
  // the lock; this one's learner takes it once started).
  { RunLock probe(run.dir); }
  // An auto domain: DomainId's, or the next one in 1..99 that no process on this machine holds,
  // so two runs started here never share one (docs/security.md); written into the config the
  // run's processes, and its monitor, read.
  // The claim is held until the run ends.
  pb::Config resolved = config;
  const int hashed = DomainId(config.transport(), config.run().run_id());
  std::optional<dds::DomainClaim> claim;
  if (config.transport().domain_id() < 0 && hashed > 0) {
    claim.emplace(dds::FirstFreeDomain(hashed, 1, 99));
    resolved.mutable_transport()->set_domain_id(claim->domain_id());
  }
  const std::string cfg = run.File("config.txtpb");
  SaveConfig(resolved, cfg);
  runtime::LaunchPlan plan;
  plan.run_id = config.run().run_id();
  plan.run_dir = run.dir;
  plan.domain_id = DomainId(resolved.transport(), config.run().run_id());
  plan.learners = config.learner().num_learners();
  plan.actors = actors;
  plan.args = [&](runtime::Role role, int index) {
    std::vector<std::string> a;
    bool with_resume = resume;
    switch (role) {
      case runtime::Role::kReplay:
        a = {"replay"};
        if (resume && accept_older_table) a.push_back("--accept-older-table");
        break;
      case runtime::Role::kLearner:
        a = {"learner"};
        if (plan.learners > 1) a.insert(a.end(), {"--rank", std::to_string(index)});
        break;
      case runtime::Role::kActor:  // a new one each time, never resumed
        a = {"actor", "--actor-id", std::to_string(index)};
        with_resume = false;
        break;
      case runtime::Role::kMonitor:
        throw Error(ErrorCode::kInternal, "the supervisor starts no monitor");
    }
    a.insert(a.end(), {"--config", cfg, "--log-level", common.log_level});
    if (with_resume) a.push_back("--resume");
    return a;
  };
  return runtime::Supervise(plan);
}

}  // namespace skysep::cli
