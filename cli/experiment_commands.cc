// experiment and report: the paper's experiment (section III) as one resumable command, and its
// tables and figures from the run directories.
#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "actor/evaluate.h"
#include "cli/commands.h"
#include "evaluation/evaluation.h"
#include "evaluation/report.h"
#include "common/seeds.h"
#include "common/checkpoint_file.h"
#include "common/config.h"
#include "common/error.h"
#include "common/log.h"
#include "common/sim/reference_policies.h"
#include "learner/checkpoint_meta.h"
#include "runtime/inproc_trainer.h"
#include "runtime/supervision.h"
#include "common/stop.h"

namespace skysep::cli {

using evaluation::EvalJson;
using evaluation::EvalTable;
using evaluation::EvaluatePolicies;
using evaluation::HeldoutCsv;
using evaluation::HeldoutMarkdown;
using evaluation::LoadRuns;
using evaluation::MarkdownTables;
using evaluation::ParsePolicy;
using evaluation::PlotFigures;
using evaluation::PolicyLabel;
using evaluation::PolicyRun;
using evaluation::PolicySpec;
using evaluation::RunSeries;
using evaluation::ScenarioRowsCsv;
using evaluation::ScenarioSet;
using evaluation::WriteCurvesCsv;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// Data rows of an episodes.csv (0 when there is none).
int64_t EpisodesLogged(const fs::path& csv) {
  std::ifstream in(csv);
  if (!in) return 0;
  std::string line;
  int64_t n = -1;
  while (std::getline(in, line)) {
    if (!line.empty()) ++n;
  }
  return std::max<int64_t>(n, 0);
}

struct ExperimentFlags {
  std::string methods = "abs-fnn,rel-fnn,abs-transformer,rel-transformer";
  std::string references = "no-drift,random,mvp";
  std::string profile;
  int64_t episodes = 0;
  std::vector<uint64_t> seeds = {1};
  std::string out;
  std::string transport = "dds";
  int actors = 1;
  int heldout_episodes = 500;
  bool heldout_only = false;
  uint64_t heldout_seed = 1000;
};

// The methods an experiment trains: the paper's four, then the variants of its discussion
// (docs/learner.md, "Attention variants"), each a set of config settings. `episodes` is the
// run's run.episodes (the schedule's episodes scale with it).
struct Method {
  const char* name;
  std::vector<std::string> (*settings)(int64_t episodes);
};

const std::vector<Method>& Methods() {
  static const std::vector<Method> kMethods = {
      {"abs-fnn", [](int64_t) { return std::vector<std::string>{"learner.architecture=abs-fnn"}; }},
      {"rel-fnn", [](int64_t) { return std::vector<std::string>{"learner.architecture=rel-fnn"}; }},
      {"abs-transformer",
       [](int64_t) { return std::vector<std::string>{"learner.architecture=abs-transformer"}; }},
      {"rel-transformer",
       [](int64_t) { return std::vector<std::string>{"learner.architecture=rel-transformer"}; }},
      {"rel-transformer-additive",
       [](int64_t) {
         return std::vector<std::string>{"learner.architecture=rel-transformer",
                                         "learner.attention=additive"};
       }},
      // The attention's learning rates fall linearly from a third of the run to zero (frozen)
      // at two thirds.
      {"rel-transformer-decay",
       [](int64_t episodes) {
         return std::vector<std::string>{
             "learner.architecture=rel-transformer",
             "learner.attention_lr_decay_start_episode=" + std::to_string(episodes / 3),
             "learner.attention_lr_decay_end_episode=" + std::to_string(2 * episodes / 3),
             "learner.attention_lr_final_scale=0"};
       }},
      {"rel-gru", [](int64_t) { return std::vector<std::string>{"learner.architecture=rel-gru"}; }},
  };
  return kMethods;
}

const Method* FindMethod(const std::string& name) {
  for (const auto& m : Methods()) {
    if (name == m.name) return &m;
  }
  return nullptr;
}

std::string MethodNames() {
  std::string out;
  for (const auto& m : Methods()) out += (out.empty() ? "" : ", ") + std::string(m.name);
  return out;
}

struct PlanItem {
  std::string name;
  bool reference;
  uint64_t seed;
  std::string run_id() const { return name + "-s" + std::to_string(seed); }
};

// Every finished run's final policy (deterministic) and the references on one held-out
// scenario set, paired against the first reference (MVP when it is one): out/heldout/.
// Skipped when heldout/ is newer than every checkpoint and lists the same policies.
void RunHeldout(const CommonOptions& common, const ExperimentFlags& f,
                const std::vector<PlanItem>& plan, const std::set<std::string>& finished) {
  auto logger = log::Get("experiment");
  std::vector<PolicySpec> specs;
  std::vector<std::string> refs;
  for (const auto& it : plan) {
    if (it.reference && std::find(refs.begin(), refs.end(), it.name) == refs.end())
      refs.push_back(it.name);
  }
  std::stable_partition(refs.begin(), refs.end(),
                        [](const std::string& r) { return r.rfind("mvp", 0) == 0; });
  for (const auto& r : refs) specs.push_back(ParsePolicy(r));
  const fs::path dir = fs::path(f.out) / "heldout";
  const fs::path json = dir / "heldout.json";
  fs::file_time_type newest =
      fs::file_time_type::min();  // not {}: the file clock's epoch is in 2174
  for (const auto& it : plan) {
    if (it.reference || !finished.count(it.run_id())) continue;
    const fs::path ckpt = fs::path(f.out) / it.run_id() / learner::kCheckpointFile;
    if (!fs::exists(ckpt)) continue;
    PolicySpec spec = ParsePolicy("checkpoint:" + ckpt.string());
    spec.display = it.run_id();
    specs.push_back(std::move(spec));
    newest = std::max(newest, fs::last_write_time(ckpt));
  }
  if (specs.size() < 2) return;
  std::string listing;
  for (const auto& s : specs) listing += PolicyLabel(s, true) + "\n";
  if (fs::exists(json) && fs::last_write_time(json) >= newest && fs::exists(dir / "policies.txt")) {
    std::ifstream in(dir / "policies.txt");
    const std::string old((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (old == listing) {
      logger->info("held-out comparison up to date in {}", dir.string());
      return;
    }
    logger->debug("held-out policies changed: was\n{}now\n{}", old, listing);
  } else {
    logger->debug("held-out comparison missing or older than a checkpoint");
  }
  std::vector<std::string> extra = {"run.seed=" + std::to_string(f.heldout_seed)};
  if (!f.profile.empty()) extra.push_back("env.profile=" + f.profile);
  const pb::Config config =
      Prepare(common, extra, /*uses_torch=*/true, nullptr, /*training=*/false);
  ScenarioSet set;
  set.params = sim::ResolveEnvParams(config.env());
  set.seed = f.heldout_seed;
  set.episodes = f.heldout_episodes;
  logger->info("held-out comparison of {} policies on {}", specs.size(), set.Describe());
  const std::vector<PolicyRun> runs =
      EvaluatePolicies(specs, set, /*deterministic=*/true, "experiment");
  fs::create_directories(dir);
  WriteFileAtomic(json.string(), EvalJson(set, runs));
  WriteFileAtomic(
      (dir / "heldout.md").string(),
      "# Held-out comparison\n\nEach run's final checkpoint (deterministic: the mean action) "
      "and the reference policies on the same scenarios, never seen in training (scenario "
      "set: " +
          set.Describe() +
          "). Paired differences against P1 with 95 % paired t "
          "intervals over scenarios; measures in docs/simulator.md.\n\n```\n" +
          EvalTable(set, runs) + "```\n");
  WriteFileAtomic((dir / "heldout.csv").string(), HeldoutCsv(runs));
  WriteFileAtomic((dir / "heldout_scenarios.csv").string(), ScenarioRowsCsv(runs));
  WriteFileAtomic((dir / "policies.txt").string(), listing);
  logger->info(
      "held-out comparison in {}: heldout.md, heldout.json, heldout.csv, "
      "heldout_scenarios.csv",
      dir.string());
}

// A reference policy's episodes, logged as a training run's are (episodes.csv, config.txtpb).
void RunReference(const pb::Config& config, const std::string& policy_name, const fs::path& dir) {
  fs::create_directories(dir);
  const sim::EnvParams params = sim::ResolveEnvParams(config.env());
  const uint64_t seed = config.run().seed();
  auto policy = sim::MakeReferencePolicy(policy_name, seeds::EvalPolicy(seed), params);
  auto logger = log::Get("experiment");
  const auto started = Clock::now();
  const actor::EvalResult r = actor::Evaluate(
      params, policy.get(), static_cast<int>(config.run().episodes()), sim::EnvSeed(seed, 0, 0),
      [&](int done, int total, double rate) {
        const double elapsed = std::chrono::duration<double>(Clock::now() - started).count();
        logger->info("{}: episode {}/{}, {:.0f} agent-steps/s, ETA {:.0f} s", policy_name, done,
                     total, rate, elapsed / done * (total - done));
      });
  std::ofstream csv(dir / "episodes.csv.tmp", std::ios::trunc);
  csv << "episode,reward,intrusions,drift_deg\n";
  for (size_t i = 0; i < r.episodes.size(); ++i) {
    const auto& e = r.episodes[i];
    csv << fmt::format("{},{:.6g},{:.6g},{:.6g}\n", i + 1, e.reward, e.intrusions, e.drift_deg);
  }
  csv.close();
  if (!csv) throw Error(ErrorCode::kIo, "cannot write " + (dir / "episodes.csv").string());
  SaveConfig(config, (dir / "config.txtpb").string());
  std::ofstream(dir / "reference_policy.txt") << policy_name << "\n";
  fs::rename(dir / "episodes.csv.tmp", dir / "episodes.csv");  // complete or absent
}

// --methods and --references name what there is, and not nothing.
void CheckRunsNamed(const std::vector<std::string>& methods,
                    const std::vector<std::string>& references) {
  for (const auto& m : methods) {
    if (FindMethod(m) == nullptr) {
      throw Error(ErrorCode::kInvalidArgument,
                  "--methods: '" + m + "' is not one of " + MethodNames());
    }
  }
  for (const auto& r : references) {
    if (!sim::IsReferencePolicy(r)) {
      throw Error(ErrorCode::kInvalidArgument,
                  "--references: '" + r +
                      "' is not one of no-drift, random, mvp, mvp:SECONDS, "
                      "mvp:SECONDS:MARGIN, mvp:bluesky");
    }
    if (r.rfind("mvp:", 0) == 0) sim::MakeReferencePolicy(r, 1, sim::EnvParams());  // checks S
  }
  if (methods.empty() && references.empty()) {
    throw Error(ErrorCode::kInvalidArgument,
                "--methods and --references are both empty: nothing to run");
  }
}

// One run's config: the user's, with the experiment's run, seed, transport and the method's
// settings.
pb::Config ItemConfig(const CommonOptions& common, const ExperimentFlags& f, const PlanItem& it) {
  std::vector<std::string> extra = {"run.out_dir=" + f.out, "run.run_id=" + it.run_id(),
                                    "run.seed=" + std::to_string(it.seed),
                                    "transport.kind=" + f.transport};
  if (f.episodes > 0) extra.push_back("run.episodes=" + std::to_string(f.episodes));
  if (!f.profile.empty()) extra.push_back("env.profile=" + f.profile);
  pb::Config config = Prepare(common, extra, /*uses_torch=*/!it.reference);
  if (it.reference) return config;
  for (auto& s : FindMethod(it.name)->settings(config.run().episodes())) extra.push_back(s);
  return Prepare(common, extra, /*uses_torch=*/true);
}

enum class ItemOutcome {
  kAlreadyDone,  // every episode logged by an earlier session
  kLeftOut,      // not finished, and --heldout-only
  kFinished,     // run now to its end
  kFailed,       // over DDS: its processes failed (the next runs go on)
  kInterrupted,  // a stop: the experiment ends, a resume continues it
};

// Trains or evaluates one item of the plan, resuming what an earlier session began.
ItemOutcome RunItem(const CommonOptions& common, const ExperimentFlags& f, const PlanItem& it,
                    const std::string& head) {
  auto logger = log::Get("experiment");
  const fs::path dir = fs::path(f.out) / it.run_id();
  const pb::Config config = ItemConfig(common, f, it);
  const int64_t want = config.run().episodes();
  const int64_t have = EpisodesLogged(dir / "episodes.csv");
  if (have >= want) {
    logger->info("{}: done ({} episodes), skipped", head, have);
    return ItemOutcome::kAlreadyDone;
  }
  if (f.heldout_only) {
    logger->info("{}: {} of {} episodes, not finished: left out (--heldout-only)", head, have,
                 want);
    return ItemOutcome::kLeftOut;
  }
  const bool resume = !it.reference && fs::exists(dir / learner::kCheckpointFile);
  logger->info("{}: {} {} episodes{}", head, it.reference ? "evaluating" : "training", want,
               resume ? fmt::format(" (resuming after {} logged)", have) : "");
  if (it.reference) {
    RunReference(config, it.name, dir);
  } else if (config.transport().kind() == pb::DDS) {
    const int code = TrainOverDds(config, common, f.actors, resume);
    if (code == runtime::kExitInterrupted) return ItemOutcome::kInterrupted;
    if (code != 0) {  // a crash of one run does not cost the others their night
      logger->error("{}: failed (exit status {}); going on with the next run", head, code);
      return ItemOutcome::kFailed;
    }
  } else {
    runtime::InprocTrainer trainer(config, dir.string(), resume);
    trainer.Run(stop::Flag());
  }
  return stop::Requested() ? ItemOutcome::kInterrupted : ItemOutcome::kFinished;
}

int RunExperiment(const CommonOptions& common, const ExperimentFlags& f) {
  auto logger = log::Get("experiment");
  const std::vector<std::string> methods = SplitCommas(f.methods);
  const std::vector<std::string> references = SplitCommas(f.references);
  CheckRunsNamed(methods, references);
  fs::create_directories(f.out);
  std::vector<PlanItem> plan;
  for (uint64_t s : f.seeds) {
    for (const auto& r : references) plan.push_back({r, true, s});
    for (const auto& m : methods) plan.push_back({m, false, s});
  }
  // A stop ends the run under way cleanly (a resume continues it); over DDS the supervisor
  // passes it on to the run's processes.
  stop::InstallHandlers(/*supervise=*/f.transport == "dds" || f.transport == "DDS");
  const auto started = Clock::now();
  int done_now = 0;
  std::vector<std::string> failed;
  std::set<std::string> finished;
  for (size_t k = 0; k < plan.size(); ++k) {
    const std::string head = fmt::format("[{}/{}] {}", k + 1, plan.size(), plan[k].run_id());
    switch (RunItem(common, f, plan[k], head)) {
      case ItemOutcome::kAlreadyDone:
        finished.insert(plan[k].run_id());
        break;
      case ItemOutcome::kLeftOut:
        break;
      case ItemOutcome::kFailed:
        failed.push_back(plan[k].run_id());
        break;
      case ItemOutcome::kInterrupted:
        logger->warn("{}: interrupted; run the same command again to resume", head);
        return runtime::kExitInterrupted;
      case ItemOutcome::kFinished:
        ++done_now;
        finished.insert(plan[k].run_id());
        logger->info("{}: finished; {} run(s) this session in {:.0f} s", head, done_now,
                     std::chrono::duration<double>(Clock::now() - started).count());
        break;
    }
  }
  if (f.heldout_episodes > 0 || f.heldout_only) RunHeldout(common, f, plan, finished);
  if (f.heldout_only) return 0;
  if (!failed.empty()) {
    logger->error("{} of {} runs failed: {}; run the same command again to resume them",
                  failed.size(), plan.size(), fmt::join(failed, ", "));
    return 1;
  }
  logger->info(
      "experiment complete: {} runs in {}; tables and figures: skysep report {} --out "
      "REPORT_DIR",
      plan.size(), f.out, f.out);
  return 0;
}

int RunReport(const std::vector<std::string>& dirs, const std::string& out, int window) {
  auto logger = log::Get("report");
  const std::vector<RunSeries> runs = LoadRuns(dirs);
  fs::create_directories(out);
  std::string md =
      "# skysep report\n\nRuns:\n\n| method | seed | episodes | directory |\n|---|---|---|---|\n";
  for (const auto& r : runs) {
    md += fmt::format("| {} | {} | {} | `{}` |\n", r.method, r.seed, r.reward.size(), r.dir);
  }
  const std::string table_md = MarkdownTables(runs, window) + HeldoutMarkdown(dirs);
  md += "\n" + table_md;
  const std::string tables = out + "/tables.md";
  {
    std::ofstream t(tables, std::ios::trunc);
    t << table_md;
    if (!t) throw Error(ErrorCode::kIo, "cannot write '" + tables + "'");
  }
  const std::string curves = out + "/curves.csv";
  WriteCurvesCsv(runs, curves);
  logger->info("{} runs; tables in {}; plotting", runs.size(), tables);
  PlotFigures(curves, out, window);
  md +=
      "![Figure 6: reward](fig6_reward.png)\n\n![Figure 7: intrusions](fig7_intrusions.png)\n\n"
      "![Figure 8: drift](fig8_drift.png)\n";
  const std::string report = out + "/report.md";
  std::ofstream(report, std::ios::trunc) << md;
  std::cout << table_md;
  logger->info(
      "report in {}: report.md, tables.md, curves.csv, fig6_reward.png, "
      "fig7_intrusions.png, fig8_drift.png",
      out);
  return 0;
}

}  // namespace

void AddExperimentCommands(CLI::App* app, CommandContext* ctx) {
  {
    CLI::App* cmd = app->add_subcommand(
        "experiment",
        "Train each method and run the reference policies, resumable (the paper's experiment)");
    auto common = AddCommonOptions(cmd);
    auto f = std::make_shared<ExperimentFlags>();
    cmd->add_option("--methods", f->methods, "Comma-separated methods: " + MethodNames())
        ->capture_default_str();
    cmd->add_option("--references", f->references,
                    "Comma-separated reference policies (may be empty)")
        ->capture_default_str();
    cmd->add_option("--profile", f->profile, "paper or atcenv (= --set env.profile=...)")
        ->check(CLI::IsMember({"paper", "atcenv"}, CLI::ignore_case));
    cmd->add_option("--episodes", f->episodes, "Episodes per run (= --set run.episodes=N)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--seeds", f->seeds, "Seeds; each method runs once per seed (1 2 3 or 1,2,3)")
        ->delimiter(',')
        ->capture_default_str();
    cmd->add_option("--out", f->out, "Experiment directory: one run directory per method and seed")
        ->required();
    cmd->add_option("--transport", f->transport, "dds (all-in-one runtime) or inproc")
        ->check(CLI::IsMember({"inproc", "dds"}, CLI::ignore_case))
        ->capture_default_str();
    CLI::Option* actors = cmd->add_option("--actors", f->actors, "Actor processes per run (dds)")
                              ->check(CLI::Range(1, 64))
                              ->capture_default_str();
    cmd->add_option("--heldout-episodes", f->heldout_episodes,
                    "Scenarios of the held-out comparison of the final policies (0: none)")
        ->check(CLI::Range(0, 1000000))
        ->capture_default_str();
    cmd->add_flag("--heldout-only", f->heldout_only,
                  "Train nothing: compare the runs finished so far on the held-out set");
    cmd->add_option("--heldout-seed", f->heldout_seed,
                    "Seed of the held-out scenario set (keep it apart from the training seeds)")
        ->capture_default_str();
    cmd->callback([ctx, common, f, actors] {
      ctx->action = [common, f, actors] {
        if (actors->count() > 0 && (f->transport == "inproc" || f->transport == "INPROC")) {
          throw Error(
              ErrorCode::kInvalidArgument,
              fmt::format("--actors = {}: only --transport dds starts actor processes", f->actors));
        }
        return RunExperiment(*common, *f);
      };
    });
  }
  {
    CLI::App* cmd =
        app->add_subcommand("report", "Tables VI-VIII and figures 6-8 from run directories");
    auto common = AddCommonOptions(cmd);
    auto dirs = std::make_shared<std::vector<std::string>>();
    auto out = std::make_shared<std::string>();
    auto window = std::make_shared<int>(100);
    cmd->add_option("dirs", *dirs, "Experiment or run directories")->required();
    cmd->add_option("--out", *out, "Report directory")->required();
    cmd->add_option("--window", *window, "Rolling-average window, episodes")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    cmd->callback([ctx, common, dirs, out, window] {
      ctx->action = [common, dirs, out, window] {
        log::SetupLogging(log::ParseLevel(common->log_level), common->log_file);
        return RunReport(*dirs, *out, *window);
      };
    });
  }
}

}  // namespace skysep::cli
