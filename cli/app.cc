#include "cli/app.h"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <new>
#include <string>

#include <dds/version.h>
#include <google/protobuf/stubs/common.h>

#include "cli/commands.h"
#include "cli/validate.h"
#include "common/blas_env.h"
#include "common/build_info.h"
#include "common/config.h"
#include "common/error.h"
#include "common/log.h"
#include "common/nets/precision.h"
#include "common/torch_runtime.h"
#include "export/onnx_export.h"
#include "export/policy_check.h"
#include "learner/checkpoint_meta.h"
#include "runtime/graph.h"

namespace skysep::cli {
namespace {

std::string VersionText() {
  const std::string core = BlasCoreName();
  const nets::PrecisionChoice precision =
      nets::ResolvePrecision(pb::AUTO, nets::DetectBf16Support());
  return fmt::format(
      "skysep {} (commit {}; LibTorch {}, Cyclone DDS {}, protobuf {}; BLAS: {}; "
      "learner precision auto: {}, {})",
      kVersion, GitCommit(), TORCH_VERSION_STRING, DDS_VERSION,
      google::protobuf::internal::VersionString(GOOGLE_PROTOBUF_VERSION),
      core.empty() ? "not OpenBLAS" : "OpenBLAS, " + core + " kernel", precision.name(),
      precision.reason.substr(6));  // drop the "auto: "
}

}  // namespace

std::shared_ptr<CommonOptions> AddCommonOptions(CLI::App* cmd) {
  auto o = std::make_shared<CommonOptions>();
  cmd->add_option("--config", o->config_file, "Config file (protobuf text format)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", o->overrides, "Override one field: section.field=value (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--log-level", o->log_level, "trace, debug, info, warn, error or off")
      ->capture_default_str();
  cmd->add_option("--log-file", o->log_file, "Also write the log to this file");
  return o;
}

pb::Config Prepare(const CommonOptions& o, const std::vector<std::string>& extra, bool uses_torch,
                   const pb::Config* base, bool training) {
  log::SetupLogging(log::ParseLevel(o.log_level), o.log_file);
  std::vector<std::string> overrides = o.overrides;
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  pb::Config config = BuildConfig(o.config_file, overrides, base);
  ValidateConfig(config, training ? ConfigScope::kTraining : ConfigScope::kSimulation);
  if (uses_torch) {
    const int threads = SetTorchThreads(config.runtime().torch_threads());
    const std::string core = BlasCoreName();
    log::Get("skysep")->debug("LibTorch threads: {}; BLAS: {}", threads,
                              core.empty() ? "not OpenBLAS" : "OpenBLAS " + core);
  }
  return config;
}

void RefuseNonSimulationOverrides(const CommonOptions& o, const std::string& command) {
  for (const std::string& assignment : o.overrides) {
    const std::string section = assignment.substr(0, assignment.find_first_of(".="));
    if (section != "run" && section != "runtime" && section != "env") {
      throw Error(ErrorCode::kInvalidArgument,
                  "--set " + assignment + ": `" + command +
                      "` reads only the run, runtime and "
                      "env sections (a checkpoint fixes the learner's settings), so this override "
                      "would have no effect");
    }
  }
}

void AddConfigCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd =
      app->add_subcommand("config", "Print the effective configuration (after --config and --set)");
  auto common = AddCommonOptions(cmd);
  cmd->callback([ctx, common] {
    ctx->action = [common] {
      std::cout << ConfigToText(Prepare(*common, {}, /*uses_torch=*/false));
      return 0;
    };
  });
}

void AddTopicsCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand(
      "topics", "Print the run graph (runtime/graph.h): every DDS topic, its QoS and its roles");
  auto what = std::make_shared<std::string>("topics");
  cmd->add_option("--as", *what,
                  "topics: the topic table (Markdown); roles: what each role publishes and reads; "
                  "grants: the permission lines of deploy/security/make-credentials.sh")
      ->check(CLI::IsMember({"topics", "roles", "grants"}));
  cmd->callback([ctx, what] {
    ctx->action = [what] {
      std::cout << (*what == "grants"  ? runtime::GrantLines()
                    : *what == "roles" ? runtime::RoleTableMarkdown()
                                       : runtime::TopicTableMarkdown());
      return 0;
    };
  });
}

void AddCheckpointCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand("checkpoint", "Work on checkpoint files");
  cmd->require_subcommand(1);
  CLI::App* up = cmd->add_subcommand(
      "upgrade",
      "Convert format-1 checkpoints (networks as a TorchScript archive, which can run code when "
      "LibTorch loads it) to format 2 (a tensor table skysep parses itself). The archive is read "
      "as data; one holding code is refused. Each PATH is a checkpoint file or a run directory "
      "(its checkpoint.skyckpt and actor.skyckpt)");
  auto paths = std::make_shared<std::vector<std::string>>();
  auto no_backup = std::make_shared<bool>(false);
  up->add_option("PATH", *paths, "checkpoint files or run directories")->required();
  up->add_flag("--no-backup", *no_backup,
               "do not keep the format-1 file beside the new one as PATH.format1");
  up->callback([ctx, paths, no_backup] {
    ctx->action = [paths, no_backup] {
      std::vector<std::string> files;
      for (const auto& p : *paths) {
        if (!std::filesystem::is_directory(p)) {
          files.push_back(p);
          continue;
        }
        const size_t before = files.size();
        for (const char* name : {learner::kCheckpointFile, learner::kActorFile}) {
          const auto f = std::filesystem::path(p) / name;
          if (std::filesystem::exists(f)) files.push_back(f.string());
        }
        if (files.size() == before) {
          throw Error(ErrorCode::kNotFound, "'" + p + "' holds no " +
                                                std::string(learner::kCheckpointFile) + " or " +
                                                learner::kActorFile);
        }
      }
      for (const auto& f : files) {
        std::cout << learner::UpgradeCheckpoint(f, /*keep_backup=*/!*no_backup) << "\n";
      }
      return 0;
    };
  });
}

void AddExportCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand(
      "export",
      "Export a trained policy for other programs (ONNX and policy.json, docs/export.md)");
  auto from = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>("policy.onnx");
  auto check_rows = std::make_shared<int64_t>(0);
  auto verify = std::make_shared<std::string>();
  CLI::Option* onnx =
      cmd->add_option("--onnx", *from, "the run directory or checkpoint file to export");
  cmd->add_option("--verify", *verify,
                  "instead: check that an exported POLICY.onnx and the policy.json beside it "
                  "agree (inputs, shapes, features, outputs, opset)")
      ->excludes(onnx);
  cmd->add_option("--out", *out, "the ONNX file to write; policy.json goes beside it")
      ->capture_default_str();
  cmd->add_option("--check-rows", *check_rows,
                  "also record this many observations of held-out flights and LibTorch's "
                  "outputs for them, in OUT.check.bin, to check another runtime against")
      ->check(CLI::Range(int64_t{0}, int64_t{1000000}));
  auto common = AddCommonOptions(cmd);
  cmd->callback([ctx, from, out, check_rows, verify, common] {
    ctx->action = [from, out, check_rows, verify, common] {
      Prepare(*common, {}, /*uses_torch=*/verify->empty(), nullptr, /*training=*/false);
      if (!verify->empty()) {
        std::cout << exporter::VerifyOnnxPolicy(*verify);
        return 0;
      }
      if (from->empty()) {
        throw Error(ErrorCode::kInvalidArgument,
                    "export: name the policy to export (--onnx RUN_DIR|CHECKPOINT) or to check "
                    "(--verify POLICY.onnx)");
      }
      std::cout << exporter::WriteOnnxPolicy(*from, *out, *check_rows);
      return 0;
    };
  });
}

int Main(int argc, char** argv) {
  CLI::App app{"skysep: multi-agent reinforcement learning for air-traffic conflict resolution"};
  app.require_subcommand(1);
  bool show_version = false;
  app.add_flag("--version", show_version, "Print the version and exit");
  app.set_version_flag();  // --version is the flag above, so that it can name the BLAS kernel

  CommandContext ctx;
  AddConfigCommand(&app, &ctx);
  AddTopicsCommand(&app, &ctx);
  AddCheckpointCommand(&app, &ctx);
  AddExportCommand(&app, &ctx);
  AddTrainCommand(&app, &ctx);
  AddRuntimeCommands(&app, &ctx);
  AddMonitorCommand(&app, &ctx);
  AddEvalCommand(&app, &ctx);
  AddSweepCommand(&app, &ctx);
  AddTuneMvpCommand(&app, &ctx);
  AddStressCommand(&app, &ctx);
  AddFrontierCommand(&app, &ctx);
  AddRenderCommand(&app, &ctx);
  AddNormstatsCommand(&app, &ctx);
  AddScenariosCommand(&app, &ctx);
  AddExperimentCommands(&app, &ctx);
  AddBenchCommand(&app, &ctx);

  app.preparse_callback([&](size_t) {
    for (int i = 1; i < argc; ++i) {
      if (std::string(argv[i]) == "--version") app.require_subcommand(0, 1);
    }
  });

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the message (or the help); every usage error exits 2, as documented.
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (show_version) {
    std::cout << VersionText() << "\n";
    return 0;
  }
  try {
    return ctx.action ? ctx.action() : 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "skysep: %s: %s\n", ErrorCodeName(e.code()), e.what());
    return ExitCode(e.code());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "skysep: out of memory\n");
    return 1;
  } catch (const std::exception& e) {  // from a library (LibTorch, protobuf, the standard one)
    std::fprintf(stderr, "skysep: internal error: %s\n", e.what());
    return 1;
  }
}

}  // namespace skysep::cli
