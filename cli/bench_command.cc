// skysep bench: this machine's simulator, actor and SAC update speed, the GEMM bound at each
// precision, and what they imply for the reduced and the paper protocol.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>

#include <google/protobuf/text_format.h>

#include "cli/commands.h"
#include "cli/protocols.h"
#include "common/blas_env.h"
#include "common/error.h"
#include "common/nets/architecture.h"
#include "common/nets/precision.h"
#include "common/sim/env.h"
#include "common/sim/reference_policies.h"
#include "common/torch_runtime.h"
#include "learner/speed.h"
#include "runtime/bench_paths.h"

namespace skysep::cli {
namespace {

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

pb::Architecture ParseArchitecture(const std::string& name) {
  for (pb::Architecture a :
       {pb::ABS_FNN, pb::REL_FNN, pb::ABS_TRANSFORMER, pb::REL_TRANSFORMER, pb::REL_GRU}) {
    if (name == nets::ArchitectureName(a)) return a;
  }
  throw Error(ErrorCode::kInvalidArgument,
              "--architectures: '" + name +
                  "' is not one of abs-fnn, "
                  "rel-fnn, abs-transformer, rel-transformer, rel-gru");
}

const char* ModeName(pb::BatchMode m) {
  return m == pb::JOINT_STEPS ? "joint_steps" : "agent_rows";
}

// Agent-steps/s of one env stepping with random actions (step, reward, metrics), one core.
double SimAgentStepsPerS(const sim::EnvParams& params, double seconds) {
  sim::Env env(params, 1);
  auto policy = sim::MakeReferencePolicy("random", 2, params);
  std::vector<double> actions(static_cast<size_t>(2 * params.num_aircraft));
  int64_t steps = 0;
  const double t0 = NowS();
  double t = t0;
  env.Reset();
  while (t - t0 < seconds) {
    for (int k = 0; k < 50; ++k) {
      if (env.done()) env.Reset();
      policy->Act(env.scene(), env.kinematics(), actions);
      env.Step(actions);
      ++steps;
    }
    t = NowS();
  }
  return static_cast<double>(steps) * params.num_aircraft / (t - t0);
}

struct UpdateRow {
  pb::Architecture architecture;
  pb::BatchMode mode;
  bool bf16;
  double ms;
  int64_t rows;
};

struct Protocol {
  std::string name;
  pb::Config config;
  int64_t updates() const {
    return config.run().episodes() * config.env().episode_steps() /
           config.learner().update_every_env_steps();
  }
};

Protocol ParseProtocol(const std::string& name, const char* text) {
  Protocol p{name, {}};
  if (!google::protobuf::TextFormat::ParseFromString(text, &p.config)) {
    throw Error(ErrorCode::kInternal, "the built-in " + name + " protocol does not parse");
  }
  return p;
}

struct Flags {
  std::vector<std::string> architectures = {"abs-fnn", "rel-fnn", "abs-transformer",
                                            "rel-transformer"};
  std::vector<std::string> batch_modes = {"agent_rows", "joint_steps"};
  std::vector<std::string> precisions;  // empty: fp32, and bf16 when the CPU has it
  int threads = 0;
  int iterations = 3;
  double min_seconds = 2;
  bool json = false;
};

// Everything bench measures on this machine, and the protocol estimates derived from it.
struct BenchResult {
  int threads = 0;
  std::string core;  // OpenBLAS's core type; empty when not OpenBLAS
  nets::PrecisionChoice auto_choice;
  int num_envs = 0;
  int num_aircraft = 0;
  double sim_rate = 0;            // agent-steps/s
  std::map<bool, double> gflops;  // by bf16
  std::map<pb::Architecture, double> actor_ms;
  std::map<std::pair<pb::Architecture, pb::BatchMode>, double> batch_ms;
  std::vector<UpdateRow> rows;
  bool best = false;  // the precision of the estimates: bf16?
  std::vector<Protocol> protocols;
  // Hours per protocol and architecture: the learner's updates alone, and with what else each
  // update needs on the same cores (the actor steps that feed it: update_every_env_steps joint
  // steps, num_envs per actor step; and its batch path); absent where its batch mode was not
  // measured.
  struct Estimate {
    double hours = -1, learner_hours = -1;
  };
  std::map<std::string, std::map<pb::Architecture, Estimate>> estimates;

  double BoundMs(const UpdateRow& r) const {
    return learner::GemmBoundMs(r.rows, gflops.at(r.bf16));
  }
};

// The precisions to time: --precision, or fp32 and bf16 when the CPU has it.
std::vector<bool> Precisions(const Flags& f, const nets::PrecisionChoice& auto_choice) {
  std::vector<bool> precisions;
  if (f.precisions.empty()) {
    precisions.push_back(false);
    if (auto_choice.bf16) precisions.push_back(true);
    return precisions;
  }
  for (const auto& p : f.precisions) {
    const bool bf16 = p == "bf16" || (p == "auto" && auto_choice.bf16);
    if (std::find(precisions.begin(), precisions.end(), bf16) == precisions.end()) {
      precisions.push_back(bf16);
    }
  }
  return precisions;
}

// Times every part, logging each figure to stderr as it comes.
void Measure(const pb::Config& config, const Flags& f, const std::vector<bool>& precisions,
             BenchResult* r) {
  std::vector<pb::Architecture> archs;
  for (const auto& a : f.architectures) archs.push_back(ParseArchitecture(a));
  std::vector<pb::BatchMode> modes;
  for (const auto& m : f.batch_modes) {
    modes.push_back(m == "joint_steps" ? pb::JOINT_STEPS : pb::AGENT_ROWS);
  }
  const sim::EnvParams params = sim::ResolveEnvParams(config.env());
  r->num_aircraft = params.num_aircraft;
  r->num_envs = config.actor().num_envs();
  r->sim_rate = SimAgentStepsPerS(params, 1.0);
  std::fprintf(stderr, "bench: simulator %.2f M agent-steps/s (%d aircraft, one env)\n",
               r->sim_rate / 1e6, params.num_aircraft);
  for (bool bf16 : precisions) {
    r->gflops[bf16] = learner::MeasureGemmGflops(bf16, 1.0);
    std::fprintf(stderr, "bench: GEMM 2048x256x256 %s %.0f GFLOP/s\n", bf16 ? "bf16" : "fp32",
                 r->gflops[bf16]);
  }
  for (pb::Architecture a : archs) {
    r->actor_ms[a] = runtime::ActorStepMs(config, a, 1.0);
    std::fprintf(stderr, "bench: actor step %s %.2f ms (%d envs)\n", nets::ArchitectureName(a),
                 r->actor_ms[a], r->num_envs);
  }
  for (pb::BatchMode m : modes) {
    for (pb::Architecture a : archs) {
      r->batch_ms[{a, m}] = runtime::BatchPathMs(config, a, m, 1.0);
      std::fprintf(stderr, "bench: batch path %s %s %.1f ms (sample, encode, decode, featurise)\n",
                   nets::ArchitectureName(a), ModeName(m), r->batch_ms[{a, m}]);
    }
  }
  const size_t total = archs.size() * modes.size() * precisions.size();
  for (pb::BatchMode m : modes) {
    for (pb::Architecture a : archs) {
      for (bool bf16 : precisions) {
        learner::UpdateBench bench(a, m, bf16, config.learner().batch_size());
        const double ms = bench.MedianMs(f.iterations, f.min_seconds);
        r->rows.push_back({a, m, bf16, ms, bench.rows()});
        std::fprintf(stderr, "bench: update %zu/%zu: %s %s %s %.1f ms\n", r->rows.size(), total,
                     nets::ArchitectureName(a), ModeName(m), bf16 ? "bf16" : "fp32", ms);
      }
    }
  }
}

// The protocols' hours at the precision a run with this config would use here
// (learner.precision, auto by default), or the first one measured when that one was not.
void Estimate(const pb::Config& config, const nets::Bf16Support& support,
              const std::vector<bool>& precisions, BenchResult* r) {
  r->protocols = {ParseProtocol("reduced", kReducedProtocol),
                  ParseProtocol("paper", kPaperProtocol)};
  const bool run_bf16 = nets::ResolvePrecision(config.learner().precision(), support).bf16;
  r->best = std::find(precisions.begin(), precisions.end(), run_bf16) != precisions.end()
                ? run_bf16
                : precisions.front();
  const auto update_ms = [&](pb::Architecture a, pb::BatchMode m) -> double {
    for (const auto& row : r->rows) {
      if (row.architecture == a && row.mode == m && row.bf16 == r->best) return row.ms;
    }
    return -1;
  };
  for (const auto& p : r->protocols) {
    for (const auto& [a, actor_ms] : r->actor_ms) {
      const pb::BatchMode mode = p.config.learner().batch_mode();
      const double ms = update_ms(a, mode);
      if (ms < 0) continue;
      const double actor_steps_per_update =
          static_cast<double>(p.config.learner().update_every_env_steps()) /
          std::max(1, p.config.actor().num_envs());
      BenchResult::Estimate e;
      e.learner_hours = p.updates() * ms / 3.6e6;
      e.hours =
          p.updates() * (ms + actor_steps_per_update * actor_ms + r->batch_ms[{a, mode}]) / 3.6e6;
      r->estimates[p.name][a] = e;
    }
  }
}

std::string BenchJson(const BenchResult& r) {
  std::string out = fmt::format(
      "{{\"threads\": {}, \"blas\": \"{}\", \"precision_auto\": \"{}\", \"precision_reason\": "
      "\"{}\", \"sim_agent_steps_per_s\": {:.0f}, \"gemm_gflops\": {{",
      r.threads, r.core, r.auto_choice.name(), r.auto_choice.reason, r.sim_rate);
  const auto sep = [](bool* first) {
    const char* s = *first ? "" : ", ";
    *first = false;
    return s;
  };
  bool first = true;
  for (const auto& [bf16, g] : r.gflops) {
    out += fmt::format("{}\"{}\": {:.1f}", sep(&first), bf16 ? "bf16" : "fp32", g);
  }
  out += "}, \"actor_step_ms\": {";
  first = true;
  for (const auto& [a, ms] : r.actor_ms) {
    out += fmt::format("{}\"{}\": {:.3f}", sep(&first), nets::ArchitectureName(a), ms);
  }
  out += "}, \"batch_path_ms\": [";
  first = true;
  for (const auto& [key, ms] : r.batch_ms) {
    out += fmt::format("{}{{\"architecture\": \"{}\", \"batch_mode\": \"{}\", \"ms\": {:.2f}}}",
                       sep(&first), nets::ArchitectureName(key.first), ModeName(key.second), ms);
  }
  out += "], \"updates\": [";
  first = true;
  for (const auto& row : r.rows) {
    const bool fnn = !nets::ReadsTokens(row.architecture);
    out += fmt::format(
        "{}{{\"architecture\": \"{}\", \"batch_mode\": \"{}\", \"precision\": \"{}\", "
        "\"threads\": {}, \"rows\": {}, \"ms\": {:.2f}, \"gemm_bound_ms\": {}}}",
        sep(&first), nets::ArchitectureName(row.architecture), ModeName(row.mode),
        row.bf16 ? "bf16" : "fp32", r.threads, row.rows, row.ms,
        fnn ? fmt::format("{:.2f}", r.BoundMs(row)) : std::string("null"));
  }
  out += fmt::format("], \"protocol_precision\": \"{}\", \"protocol_hours\": {{",
                     r.best ? "bf16" : "fp32");
  std::string learner_only = "\"protocol_learner_hours\": {";
  first = true;
  for (const auto& p : r.protocols) {
    const char* s = sep(&first);
    out += fmt::format("{}\"{}\": {{", s, p.name);
    learner_only += fmt::format("{}\"{}\": {{", s, p.name);
    bool inner = true;
    const auto found = r.estimates.find(p.name);
    if (found != r.estimates.end()) {
      for (const auto& [a, e] : found->second) {
        const char* t = sep(&inner);
        out += fmt::format("{}\"{}\": {:.3f}", t, nets::ArchitectureName(a), e.hours);
        learner_only +=
            fmt::format("{}\"{}\": {:.3f}", t, nets::ArchitectureName(a), e.learner_hours);
      }
    }
    out += "}";
    learner_only += "}";
  }
  return out + "}, " + learner_only + "}}\n";
}

std::string BenchText(const BenchResult& r, const Flags& f) {
  std::string out =
      fmt::format("skysep bench: {} thread(s), BLAS {}, learner.precision auto = {} ({})\n",
                  r.threads, r.core.empty() ? "not OpenBLAS" : "OpenBLAS " + r.core,
                  r.auto_choice.name(), r.auto_choice.reason);
  out += fmt::format("simulator: {:.2f} M agent-steps/s ({} aircraft, one env, one core)\n",
                     r.sim_rate / 1e6, r.num_aircraft);
  for (const auto& [bf16, g] : r.gflops) {
    out += fmt::format("GEMM 2048x256 by 256x256, {}: {:.0f} GFLOP/s\n", bf16 ? "bf16" : "fp32", g);
  }
  out += fmt::format(
      "\nSAC update, median of at least {} updates and {} s (ms; bound = the FNN "
      "update's GEMM FLOPs at the GEMM rate above)\n",
      f.iterations, f.min_seconds);
  out += fmt::format("{:<16} {:<12} {:>7} {:>10} {:>10} {:>9}\n", "architecture", "batch", "rows",
                     "precision", "ms", "x bound");
  for (const auto& row : r.rows) {
    const bool fnn = !nets::ReadsTokens(row.architecture);
    out += fmt::format("{:<16} {:<12} {:>7} {:>10} {:>10.1f} {:>9}\n",
                       nets::ArchitectureName(row.architecture), ModeName(row.mode), row.rows,
                       row.bf16 ? "bf16" : "fp32", row.ms,
                       fnn ? fmt::format("{:.2f}", row.ms / r.BoundMs(row)) : std::string("-"));
  }
  out += fmt::format("\nActor step ({} envs, one batched inference):", r.num_envs);
  for (const auto& [a, ms] : r.actor_ms) {
    out += fmt::format(" {} {:.2f} ms", nets::ArchitectureName(a), ms);
  }
  out += "\nBatch path per update (replay sample, encode, decode, featurise):";
  for (const auto& [key, ms] : r.batch_ms) {
    out += fmt::format(" {} {} {:.1f} ms", nets::ArchitectureName(key.first), ModeName(key.second),
                       ms);
  }
  out += fmt::format(
      "\n\nEstimated hours per method ({} updates; update + batch path + actor "
      "steps on these cores, the updates alone in brackets):\n",
      r.best ? "bf16" : "fp32");
  for (const auto& p : r.protocols) {
    out += fmt::format("  {} ({} episodes, {} updates of {} {}):", p.name,
                       p.config.run().episodes(), p.updates(), p.config.learner().batch_size(),
                       ModeName(p.config.learner().batch_mode()));
    const auto found = r.estimates.find(p.name);
    if (found == r.estimates.end()) {
      out += " its batch mode was not measured";
    } else {
      for (const auto& [a, e] : found->second) {
        out += fmt::format(" {} {:.2f} h ({:.2f})", nets::ArchitectureName(a), e.hours,
                           e.learner_hours);
      }
    }
    out += "\n";
  }
  return out;
}

int RunBench(const CommonOptions& common, const Flags& f) {
  const pb::Config config = Prepare(common, {}, /*uses_torch=*/true);
  BenchResult r;
  r.threads = SetTorchThreads(f.threads > 0 ? f.threads : config.runtime().torch_threads());
  const nets::Bf16Support support = nets::DetectBf16Support();
  r.auto_choice = nets::ResolvePrecision(pb::AUTO, support);
  r.core = BlasCoreName();
  std::fprintf(stderr, "bench: %d LibTorch thread(s), BLAS %s; learner.precision auto = %s (%s)\n",
               r.threads, r.core.empty() ? "not OpenBLAS" : ("OpenBLAS " + r.core).c_str(),
               r.auto_choice.name(), r.auto_choice.reason.c_str());
  const std::vector<bool> precisions = Precisions(f, r.auto_choice);
  Measure(config, f, precisions, &r);
  Estimate(config, support, precisions, &r);
  std::cout << (f.json ? BenchJson(r) : BenchText(r, f));
  return 0;
}

}  // namespace

void AddBenchCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand(
      "bench",
      "Measure this machine: simulator, actor and SAC update speed, GEMM bound, protocol times");
  auto common = AddCommonOptions(cmd);
  auto f = std::make_shared<Flags>();
  cmd->add_option("--architectures", f->architectures, "Comma-separated architectures")
      ->delimiter(',')
      ->check(
          CLI::IsMember({"abs-fnn", "rel-fnn", "abs-transformer", "rel-transformer", "rel-gru"}))
      ->capture_default_str();
  cmd->add_option("--batch-mode", f->batch_modes, "joint_steps and/or agent_rows, comma-separated")
      ->delimiter(',')
      ->check(CLI::IsMember({"joint_steps", "agent_rows"}))
      ->capture_default_str();
  cmd->add_option(
         "--precision", f->precisions,
         "fp32, bf16 and/or auto, comma-separated (default: fp32, and bf16 when the CPU has it)")
      ->delimiter(',')
      ->check(CLI::IsMember({"fp32", "bf16", "auto"}));
  cmd->add_option("--threads", f->threads,
                  "LibTorch threads (default: runtime.torch_threads; 0 = all cores)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--iterations", f->iterations, "Timed updates per row at least (median reported)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--min-seconds", f->min_seconds,
                  "Time each row for at least this long, up to 1,000 updates")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_flag("--json", f->json, "Print one JSON object instead of tables");
  cmd->callback([ctx, common, f] { ctx->action = [common, f] { return RunBench(*common, *f); }; });
}

}  // namespace skysep::cli
