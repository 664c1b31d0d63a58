// The distributed runtime's process commands (replay, learner, actor): their flags; the
// processes themselves are runtime/processes.h.
#include <memory>
#include <string>

#include "cli/commands.h"
#include "common/stop.h"
#include "common/torch_runtime.h"
#include "replay/table_file.h"
#include "runtime/processes.h"

namespace skysep::cli {
namespace {

struct ProcessFlags {
  uint32_t actor_id = 0;
  int rank = 0;
  bool resume = false;
  bool accept_older_table = false;
};

}  // namespace

void AddRuntimeCommands(CLI::App* app, CommandContext* ctx) {
  {
    CLI::App* cmd = app->add_subcommand("replay", "Run the replay-buffer service");
    auto common = AddCommonOptions(cmd);
    auto f = std::make_shared<ProcessFlags>();
    cmd->add_flag("--resume", f->resume,
                  std::string("Restore the run's replay table (") + replay::kTableFile +
                      ", saved when the service stops)");
    cmd->add_flag("--accept-older-table", f->accept_older_table,
                  "With --resume: restore a table saved before the checkpoint (warned)");
    cmd->callback([ctx, common, f] {
      ctx->action = [common, f] {
        const pb::Config c = Prepare(*common, {}, false);
        stop::InstallHandlers();
        return runtime::RunReplayProcess(c, f->resume, f->accept_older_table);
      };
    });
  }
  {
    CLI::App* cmd = app->add_subcommand("learner", "Run the SAC learner process");
    auto common = AddCommonOptions(cmd);
    auto f = std::make_shared<ProcessFlags>();
    cmd->add_flag("--resume", f->resume, "Continue from the run's checkpoint");
    cmd->add_option("--rank", f->rank,
                    "This process's rank among learner.num_learners data-parallel learners "
                    "(rank 0 reads and writes the run directory)")
        ->check(CLI::Range(0, 63));
    cmd->callback([ctx, common, f] {
      ctx->action = [common, f] {
        const pb::Config c = Prepare(*common, {}, true);
        stop::InstallHandlers();
        return runtime::RunLearnerProcess(c, f->resume, f->rank);
      };
    });
  }
  {
    CLI::App* cmd =
        app->add_subcommand("actor", "Run an actor process: step scenarios, publish transitions");
    auto common = AddCommonOptions(cmd);
    auto f = std::make_shared<ProcessFlags>();
    cmd->add_option("--actor-id", f->actor_id, "This actor's id, unique in the run")
        ->check(CLI::Range(0, 100000));
    cmd->callback([ctx, common, f] {
      ctx->action = [common, f] {
        const pb::Config c = Prepare(*common, {}, false);
        SetTorchThreads(1);
        stop::InstallHandlers();
        return runtime::RunActorProcess(c, f->actor_id);
      };
    });
  }
}

}  // namespace skysep::cli
