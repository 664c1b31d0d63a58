// Subcommand registration. Each Add*Command adds one CLI11 subcommand whose callback stores the
// work to run in `ctx->action`; Main runs it after parsing.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "proto/config.pb.h"

namespace skysep::cli {

struct CommandContext {
  std::function<int()> action;
};

// Options every subcommand accepts.
struct CommonOptions {
  std::string config_file;
  std::vector<std::string> overrides;
  std::string log_level = "info";
  std::string log_file;
};

// Adds --config, --set, --log-level, --log-file to `cmd`; the returned options live as long
// as the app.
std::shared_ptr<CommonOptions> AddCommonOptions(CLI::App* cmd);

// Sets up logging, builds the config (`base` or the defaults, then the file, --set, then
// `extra` overrides from command-specific flags), validates it and, when `uses_torch`,
// applies LibTorch settings.
// Simulation commands pass `training = false`: they validate only run, runtime and env.
pb::Config Prepare(const CommonOptions& o, const std::vector<std::string>& extra, bool uses_torch,
                   const pb::Config* base = nullptr, bool training = true);

// Simulation commands (eval, sweep, render) read only the run, runtime and env sections (a
// checkpoint fixes the learner's): throws Error(kInvalidArgument) for a --set of any other
// section, which would have no effect.
void RefuseNonSimulationOverrides(const CommonOptions& o, const std::string& command);

// Shortcut flags of the simulator commands; each becomes an env/run override.
struct SimFlags {
  std::string profile;
  int aircraft = 0;
  int64_t seed = -1;
  std::vector<std::string> Overrides() const;
};
void AddSimFlags(CLI::App* cmd, SimFlags* f);

void AddConfigCommand(CLI::App* app, CommandContext* ctx);
void AddEvalCommand(CLI::App* app, CommandContext* ctx);
void AddSweepCommand(CLI::App* app, CommandContext* ctx);
void AddTuneMvpCommand(CLI::App* app, CommandContext* ctx);
void AddStressCommand(CLI::App* app, CommandContext* ctx);
void AddFrontierCommand(CLI::App* app, CommandContext* ctx);
void AddRenderCommand(CLI::App* app, CommandContext* ctx);
void AddNormstatsCommand(CLI::App* app, CommandContext* ctx);
void AddTrainCommand(CLI::App* app, CommandContext* ctx);
void AddMonitorCommand(CLI::App* app, CommandContext* ctx);
void AddBenchCommand(CLI::App* app, CommandContext* ctx);
// scenarios export / import: BlueSky scenario files.
void AddScenariosCommand(CLI::App* app, CommandContext* ctx);
// replay, learner and actor: the processes of the distributed runtime.
void AddRuntimeCommands(CLI::App* app, CommandContext* ctx);
// experiment and report (the paper's experiment, tables and figures).
void AddExperimentCommands(CLI::App* app, CommandContext* ctx);

// Starts replay, learner and `actors` actors on this machine and waits for the run to end.
int TrainOverDds(const pb::Config& config, const CommonOptions& common, int actors, bool resume,
                 bool accept_older_table = false);

}  // namespace skysep::cli
