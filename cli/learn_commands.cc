// train: the subcommand that trains a policy.
#include <atomic>
#include <csignal>
#include <filesystem>

#include <fmt/format.h>

#include "cli/commands.h"
#include "common/error.h"
#include "common/log.h"
#include "learner/checkpoint_meta.h"
#include "runtime/inproc_trainer.h"
#include "common/stop.h"

namespace skysep::cli {

void AddTrainCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd =
      app->add_subcommand("train", "Train a policy: all components in one process or over DDS");
  auto common = AddCommonOptions(cmd);
  struct Flags : SimFlags {
    std::string transport;
    int64_t episodes = 0;
    std::string run_id;
    std::string architecture;
    bool resume = false;
    bool accept_older_table = false;
    int actors = 1;
    int learners = 0;
  };
  auto f = std::make_shared<Flags>();
  CLI::Option* actors = cmd->add_option("--actors", f->actors, "Actor processes (DDS transport)")
                            ->check(CLI::Range(1, 64))
                            ->capture_default_str();
  cmd->add_option("--learners", f->learners,
                  "Data-parallel learner processes (= --set learner.num_learners=K; DDS transport)")
      ->check(CLI::Range(1, 64));
  cmd->add_option("--transport", f->transport, "inproc or dds (= --set transport.kind=...)")
      ->check(CLI::IsMember({"inproc", "dds"}, CLI::ignore_case));
  cmd->add_option("--episodes", f->episodes, "Episodes to train (= --set run.episodes=N)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--run-id", f->run_id, "Run name (= --set run.run_id=ID)");
  cmd->add_option("--architecture", f->architecture,
                  "abs-fnn, rel-fnn, abs-transformer, rel-transformer or rel-gru")
      ->check(CLI::IsMember({"abs-fnn", "rel-fnn", "abs-transformer", "rel-transformer", "rel-gru"},
                            CLI::ignore_case));
  cmd->add_flag("--resume", f->resume, "Continue the run from its checkpoint");
  cmd->add_flag("--accept-older-table", f->accept_older_table,
                "With --resume: restore a replay table saved before the checkpoint (it lacks the "
                "transitions in between; without this flag such a table is refused)");
  AddSimFlags(cmd, f.get());
  cmd->callback([ctx, common, f, actors] {
    ctx->action = [common, f, actors] {
      std::vector<std::string> extra = f->Overrides();
      if (!f->transport.empty()) extra.push_back("transport.kind=" + f->transport);
      if (f->episodes > 0) extra.push_back("run.episodes=" + std::to_string(f->episodes));
      if (!f->run_id.empty()) extra.push_back("run.run_id=" + f->run_id);
      if (!f->architecture.empty()) extra.push_back("learner.architecture=" + f->architecture);
      if (f->learners > 0) extra.push_back("learner.num_learners=" + std::to_string(f->learners));
      const pb::Config config = Prepare(*common, extra, /*uses_torch=*/true);
      const std::string run_dir = config.run().out_dir() + "/" + config.run().run_id();
      if (!f->resume && std::filesystem::exists(run_dir + "/" + learner::kCheckpointFile)) {
        throw Error(ErrorCode::kInvalidArgument,
                    "run '" + run_dir +
                        "' already has a checkpoint: pass --resume to continue "
                        "it, or choose another --run-id");
      }
      if (f->resume && !std::filesystem::exists(run_dir + "/" + learner::kCheckpointFile)) {
        const bool started = std::filesystem::exists(run_dir + "/episodes.csv");
        throw Error(ErrorCode::kNotFound,
                    started ? fmt::format("--resume: run '{}' has no {} yet: it stopped before "
                                          "its first checkpoint (every "
                                          "learner.checkpoint_every_updates = {} updates, and "
                                          "at a clean stop), so there is nothing to resume "
                                          "from; start it again without --resume (move its "
                                          "files aside first to keep them)",
                                          run_dir, learner::kCheckpointFile,
                                          config.learner().checkpoint_every_updates())
                            : fmt::format("--resume: no run at '{}' (no {}); check --run-id and "
                                          "run.out_dir",
                                          run_dir, learner::kCheckpointFile));
      }
      if (config.transport().kind() == pb::DDS) {
        return TrainOverDds(config, *common, f->actors, f->resume, f->accept_older_table);
      }
      if (actors->count() > 0) {
        throw Error(ErrorCode::kInvalidArgument,
                    fmt::format("--actors = {}: only --transport dds starts actor processes (this "
                                "run is in process: transport.kind = inproc)",
                                f->actors));
      }
      runtime::InprocTrainer trainer(config, run_dir, f->resume, f->accept_older_table);
      stop::InstallHandlers();
      trainer.Run(stop::Flag());
      log::Get("train")->info("outputs in {}: episodes.csv, config.txtpb, {}", run_dir,
                              learner::kCheckpointFile);
      return stop::Requested() ? 130 : 0;
    };
  });
}

}  // namespace skysep::cli
