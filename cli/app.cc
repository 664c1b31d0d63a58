#include "cli/app.h"

#include <cstdio>
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <dds/version.h>
#include <google/protobuf/stubs/common.h>

#include "cli/validate.h"
#include "common/blas_env.h"
#include "common/error.h"
#include "common/log.h"
#include "common/torch_runtime.h"

namespace skysep::cli {
namespace {

constexpr const char* kVersion = "0.1.0";

// Options every subcommand accepts.
struct CommonOptions {
  std::string config_file;
  std::vector<std::string> overrides;
  std::string log_level = "info";
  std::string log_file;
};

void AddCommonOptions(CLI::App* cmd, CommonOptions* o) {
  cmd->add_option("--config", o->config_file, "Config file (protobuf text format)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", o->overrides, "Override one field: section.field=value (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--log-level", o->log_level, "trace, debug, info, warn, error or off")
      ->capture_default_str();
  cmd->add_option("--log-file", o->log_file, "Also write the log to this file");
}

// Loads, overrides and validates the config and applies process-wide settings.
pb::Config Prepare(const CommonOptions& o, bool uses_torch) {
  log::SetupLogging(log::ParseLevel(o.log_level), o.log_file);
  pb::Config config = BuildConfig(o.config_file, o.overrides);
  ValidateConfig(config);
  if (uses_torch) {
    const int threads = SetTorchThreads(config.runtime().torch_threads());
    const std::string core = BlasCoreName();
    log::Get("skysep")->debug("LibTorch threads: {}; BLAS: {}", threads,
                              core.empty() ? "not OpenBLAS" : "OpenBLAS " + core);
  }
  return config;
}

struct Planned {
  const char* name;
  const char* description;
  const char* arrives_with;
};

// Subcommands whose implementation is not built yet: they say so and exit non-zero.
constexpr Planned kPlanned[] = {
    {"train", "Train a policy: all components in one process or over DDS", "issues #4 and #5"},
    {"actor", "Run an actor process: step scenarios, publish transitions", "issue #5"},
    {"replay", "Run the replay-buffer service", "issue #5"},
    {"learner", "Run the SAC learner process", "issue #5"},
    {"monitor", "Live view of every run on the DDS domain", "issue #5"},
    {"eval", "Evaluate a policy over episodes", "issue #3"},
    {"render", "Draw a scenario (PNG or SVG)", "issue #3"},
    {"report", "Tables and figures from experiment directories", "issue #6"},
};

std::string VersionText() {
  const std::string core = BlasCoreName();
  return fmt::format("skysep {} (LibTorch {}, Cyclone DDS {}, protobuf {}; BLAS: {})", kVersion,
                     TORCH_VERSION_STRING, DDS_VERSION,
                     google::protobuf::internal::VersionString(GOOGLE_PROTOBUF_VERSION),
                     core.empty() ? "not OpenBLAS" : "OpenBLAS, " + core + " kernel");
}

}  // namespace

int Main(int argc, char** argv) {
  CLI::App app{"skysep: multi-agent reinforcement learning for air-traffic conflict resolution"};
  app.require_subcommand(1);
  bool show_version = false;
  app.add_flag("--version", show_version, "Print the version and exit");
  app.set_version_flag();  // handled by the flag above, so it can report the BLAS kernel

  std::map<std::string, CommonOptions> options;
  std::function<int()> action;

  CLI::App* config_cmd =
      app.add_subcommand("config", "Print the effective configuration (after --config and --set)");
  AddCommonOptions(config_cmd, &options["config"]);
  config_cmd->callback([&] {
    action = [&] {
      const pb::Config config = Prepare(options["config"], /*uses_torch=*/false);
      std::cout << ConfigToText(config);
      return 0;
    };
  });

  for (const Planned& p : kPlanned) {
    CLI::App* cmd = app.add_subcommand(p.name, p.description);
    AddCommonOptions(cmd, &options[p.name]);
    cmd->allow_extras();
    cmd->callback([&action, p] {
      action = [p]() -> int {
        throw Error(ErrorCode::kNotImplemented,
                    fmt::format("'skysep {}' is not built yet (it arrives with {}); "
                                "built so far: config",
                                p.name, p.arrives_with));
      };
    });
  }

  // --version without a subcommand.
  app.preparse_callback([&](size_t) {
    for (int i = 1; i < argc; ++i) {
      if (std::string(argv[i]) == "--version") app.require_subcommand(0, 1);
    }
  });

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (show_version) {
    std::cout << VersionText() << "\n";
    return 0;
  }
  try {
    return action ? action() : 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "skysep: %s: %s\n", ErrorCodeName(e.code()), e.what());
    return ExitCode(e.code());
  }
}

}  // namespace skysep::cli
