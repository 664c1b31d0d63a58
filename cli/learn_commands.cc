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
#include "runtime/run_plan.h"
#include "runtime/supervision.h"
#include "common/stop.h"

namespace skysep::cli {

namespace {

struct TrainFlags : SimFlags {
  std::string transport;
  int64_t episodes = 0;
  std::string run_id;
  std::string architecture;
  bool resume = false;
  bool accept_older_table = false;
  int actors = 1;
  int learners = 0;
  bool actors_given = false;  // --actors on the command line

  // The config overrides all the flags stand for.
  std::vector<std::string> TrainOverrides() const {
    std::vector<std::string> extra = SimFlags::Overrides();
    if (!transport.empty()) extra.push_back("transport.kind=" + transport);
    if (episodes > 0) extra.push_back("run.episodes=" + std::to_string(episodes));
    if (!run_id.empty()) extra.push_back("run.run_id=" + run_id);
    if (!architecture.empty()) extra.push_back("learner.architecture=" + architecture);
    if (learners > 0) extra.push_back("learner.num_learners=" + std::to_string(learners));
    return extra;
  }
};

// A new run must not overwrite a checkpoint; a resume needs one.
void CheckCheckpoint(const pb::Config& config, const runtime::RunPaths& run, bool resume) {
  const bool has = std::filesystem::exists(run.checkpoint);
  if (!resume && has) {
    throw Error(ErrorCode::kInvalidArgument,
                "run '" + run.dir +
                    "' already has a checkpoint: pass --resume to continue "
                    "it, or choose another --run-id");
  }
  if (!resume || has) return;
  const bool started = std::filesystem::exists(run.File("episodes.csv"));
  throw Error(ErrorCode::kNotFound,
              started ? fmt::format("--resume: run '{}' has no {} yet: it stopped before "
                                    "its first checkpoint (every "
                                    "learner.checkpoint_every_updates = {} updates, and "
                                    "at a clean stop), so there is nothing to resume "
                                    "from; start it again without --resume (move its "
                                    "files aside first to keep them)",
                                    run.dir, learner::kCheckpointFile,
                                    config.learner().checkpoint_every_updates())
                      : fmt::format("--resume: no run at '{}' (no {}); check --run-id and "
                                    "run.out_dir",
                                    run.dir, learner::kCheckpointFile));
}

int Train(const CommonOptions& common, const TrainFlags& f) {
  const pb::Config config = Prepare(common, f.TrainOverrides(), /*uses_torch=*/true);
  const runtime::RunPaths run = runtime::RunPathsOf(config);
  CheckCheckpoint(config, run, f.resume);
  if (config.transport().kind() == pb::DDS) {
    return TrainOverDds(config, common, f.actors, f.resume, f.accept_older_table);
  }
  if (f.actors_given) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("--actors = {}: only --transport dds starts actor processes (this "
                            "run is in process: transport.kind = inproc)",
                            f.actors));
  }
  runtime::InprocTrainer trainer(config, run.dir, f.resume, f.accept_older_table);
  stop::InstallHandlers();
  trainer.Run(stop::Flag());
  log::Get("train")->info("outputs in {}: episodes.csv, config.txtpb, {}", run.dir,
                          learner::kCheckpointFile);
  return stop::Requested() ? runtime::kExitInterrupted : runtime::kExitOk;
}

}  // namespace

void AddTrainCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd =
      app->add_subcommand("train", "Train a policy: all components in one process or over DDS");
  auto common = AddCommonOptions(cmd);
  auto f = std::make_shared<TrainFlags>();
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
    f->actors_given = actors->count() > 0;
    ctx->action = [common, f] { return Train(*common, *f); };
  });
}

}  // namespace skysep::cli
