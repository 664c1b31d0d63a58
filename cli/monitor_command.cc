// `skysep monitor`: a live view of every run on the DDS domain, from the status, episode and
// trajectory topics (runtime/graph.h): a terminal line per run, optionally a CSV, and with --http
// the dashboard and /metrics (monitor/dashboard.h).
#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>

#include "cli/commands.h"
#include "runtime/credentials.h"
#include "common/config.h"
#include "common/dds_transport.h"
#include "common/error.h"
#include "common/stop.h"
#include "common/wire_checks.h"
#include "monitor/http_options.h"
#include "monitor/run_state.h"
#include "proto/wire.pb.h"
#include "runtime/endpoints.h"
#include "runtime/processes.h"
#ifdef SKYSEP_HAVE_DASHBOARD
#include "monitor/dashboard.h"
#endif

namespace skysep::cli {
namespace {

using namespace std::chrono_literals;

// The token a non-loopback dashboard requires: the file's first line, 16 characters or more.
std::string ReadToken(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorCode::kNotFound, "--http-token = '" + path + "': cannot read the file");
  std::string token;
  std::getline(in, token);
  while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back()))) token.pop_back();
  if (token.size() < 16) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("--http-token = '{}': its first line has {} characters; a token needs "
                            "16 or more (e.g. openssl rand -hex 16 > {})",
                            path, token.size(), path));
  }
  return token;
}

struct MonitorFlags {
  std::string run = "*";
  std::string csv;
  double duration_s = 0;
  double interval_s = 2;
  bool exit_when_done = false;
  std::string http;
  std::string http_token;
};

// The flags checked against each other and the config; the dashboard's options with --http.
std::optional<monitor::DashboardOptions> CheckFlags(const pb::Config& c, const MonitorFlags& f) {
  if (f.run != "*" && !ValidRunId(f.run)) {
    throw Error(ErrorCode::kInvalidArgument, "--run = '" + f.run + "': must be a run id (" +
                                                 kRunIdRule + ") or '*' for every run");
  }
  std::optional<monitor::DashboardOptions> http;
  if (!f.http.empty()) {
    http = monitor::ParseHttpAddress("--http", f.http);
    if (!f.http_token.empty()) http->token = ReadToken(f.http_token);
    if (!monitor::IsLoopback(http->host) && http->token.empty()) {
      throw Error(ErrorCode::kInvalidArgument,
                  "--http = '" + f.http +
                      "': off loopback the dashboard shows the run to "
                      "anyone who can reach it; give --http-token FILE (docs/monitoring.md)");
    }
#ifndef SKYSEP_HAVE_DASHBOARD
    throw Error(ErrorCode::kNotImplemented,
                "--http: this skysep was built without the dashboard: install the Debian "
                "package libcpp-httplib-dev (deploy/install-deps.sh --dashboard) and rebuild");
#endif
  }
  // With DDS Security, a monitor holds the credentials of the run it watches (or of a lab CA),
  // so "every run" needs a shared CA.
  if (f.run == "*" && c.transport().security() != pb::OFF && c.transport().security_dir().empty()) {
    throw Error(ErrorCode::kInvalidArgument,
                "--run '*' (every run) with DDS Security needs the runs' shared CA: give "
                "--run ID (the run's own credentials, in run.out_dir/ID/security), set "
                "transport.security_dir, or transport.security=off");
  }
  return http;
}

// --csv: appends to the file, with the header when it is new.
std::ofstream OpenCsv(const std::string& path) {
  std::ofstream csv;
  if (path.empty()) return csv;
  const bool fresh = !std::ifstream(path).good();
  csv.open(path, std::ios::app);
  if (!csv) throw Error(ErrorCode::kIo, "--csv = '" + path + "': cannot write");
  if (fresh) {
    csv << "time_s,run,actors,episodes,reward_ao100,intrusions_ao100,drift_deg_ao100,"
           "replay_transitions,inserts_per_s,samples_per_s,actor_wait_s,learner_updates,"
           "updates_per_s,critic_loss,alpha,policy_lag,learner_wait_fraction,verdict\n";
  }
  return csv;
}

// Takes what arrived (waiting up to 50 ms for episodes) into `state`; true when a run stopped.
bool Absorb(runtime::MonitorEndpoints<runtime::DdsBus>& e, monitor::MonitorState* state,
            std::mutex* mu) {
  auto eps = e.episodes->Take(50ms);
  auto rs = e.replay_status->Take(0ms);
  auto ls = e.learner_status->Take(0ms);
  auto as = e.actor_status->Take(0ms);
  auto ts = e.trajectories->Take(0ms);
  auto cs = e.control->Take(0ms);
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(*mu);
  // Statuses first: a learner's episodes_target bounds the episodes that follow.
  for (auto& s : ls) state->OnLearnerStatus(s.run_id, s.message, now);
  for (auto& s : rs) state->OnReplayStatus(s.run_id, s.message, now);
  for (auto& s : as) state->OnActorStatus(s.run_id, s.sender, s.message, now);
  for (auto& m : eps) state->OnEpisode(m.run_id, m.sender, m.message, now);
  for (auto& t : ts) state->OnTrajectory(t.run_id, t.message, now);
  bool stopped = false;
  for (auto& m : cs) {
    if (m.message.stop()) {
      state->OnStop(m.run_id);
      stopped = true;
    }
  }
  return stopped;
}

// A terminal line per run at `t` seconds, and a CSV row per run when `csv` is open.
void PrintRuns(const monitor::MonitorState& state, double t, std::ofstream* csv) {
  for (const auto& [run, v] : state.runs()) {
    const monitor::RunLine line = monitor::SummaryOf(v);
    std::cout << fmt::format("[{:7.1f}s] {}\n", t,
                             monitor::TerminalLine(run, v, state.VerdictOf(run, t), t));
    if (csv->is_open()) {
      *csv << fmt::format(
          "{:.1f},{},{},{},{:.6g},{:.6g},{:.6g},{},{:.6g},{:.6g},{:.6g},{},"
          "{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{}\n",
          t, run, v.actors.size(), v.episodes_total, line.reward, line.intrusions, line.drift_deg,
          line.replay.transitions(), line.replay.inserts_per_s(), line.replay.samples_per_s(),
          line.replay.insert_wait_s(), line.learner.updates(), line.learner.updates_per_s(),
          line.learner.critic_loss(), line.learner.alpha(), line.learner.policy_lag(),
          line.learner.wait_fraction(), state.VerdictOf(run, t).kind);
      csv->flush();
    }
  }
  std::cout.flush();
}

int RunMonitor(const CommonOptions& common, const MonitorFlags& f) {
  const pb::Config c = Prepare(common, {}, false);
  const std::optional<monitor::DashboardOptions> http = CheckFlags(c, f);
  constexpr runtime::Role kMe = runtime::Role::kMonitor;
  // A run with its own CA lives on its own domain: the one its start wrote into its config
  // (run.out_dir/RUN/config.txtpb), else DomainId's for --run.
  int domain = DomainId(c.transport(), f.run == "*" ? c.run().run_id() : f.run);
  if (c.transport().domain_id() < 0 && domain > 0) {
    const std::string saved = c.run().out_dir() + "/" + f.run + "/config.txtpb";
    if (std::filesystem::exists(saved)) {
      const int d = LoadConfigFile(saved).transport().domain_id();
      if (d >= 0) domain = d;
    }
  }
  dds::Participant p(domain, c.transport().dds_config_file(), dds::kDefaultMaxSampleBytes,
                     runtime::RunCredentials(c, f.run, std::string(runtime::RoleName(kMe))));
  // The watched runs' configs are not known here: messages are checked for what any run allows
  // (finite, from an actor, within the largest env, aircraft and step counts).
  wire::RunLimits any_run;
  any_run.num_envs = 4096;
  any_run.record.num_aircraft = 1000;
  any_run.record.episode_steps = 100000;
  runtime::DdsBus bus(p, f.run, any_run);
  auto e = runtime::OpenMonitor(bus);
  std::ofstream csv = OpenCsv(f.csv);
  stop::InstallHandlers();
  std::mutex mu;
  monitor::MonitorState state;
#ifdef SKYSEP_HAVE_DASHBOARD
  std::unique_ptr<monitor::Dashboard> dashboard;
  if (http) {
    dashboard = std::make_unique<monitor::Dashboard>(&state, &mu, *http);
    dashboard->Start();
    std::cout << fmt::format("skysep monitor: dashboard at http://{}:{}/{}\n", dashboard->host(),
                             dashboard->port(), http->token.empty() ? "" : " (token required)");
  }
#endif
  const auto interval = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(f.interval_s));
  auto next = std::chrono::steady_clock::now() + interval;
  std::cout << "skysep monitor: domain " << domain << ", run " << (f.run == "*" ? "any" : f.run)
            << " (Ctrl-C to stop)\n";
  bool run_done = false;
  while (!stop::Requested()) {
    run_done = Absorb(e, &state, &mu) || run_done;
    const auto now = std::chrono::steady_clock::now();
    if (now < next && !run_done) continue;
    next = now + interval;
    std::lock_guard<std::mutex> lock(mu);
    const double t = state.SecondsAt(now);
    PrintRuns(state, t, &csv);
    if (f.duration_s > 0 && t >= f.duration_s) break;
    if (f.exit_when_done && run_done) {
      std::cout << "skysep monitor: the run stopped\n";
      break;
    }
  }
  std::cout.flush();
  return runtime::EndWithin(0, runtime::kTeardownLimit, "monitor");
}

}  // namespace

void AddMonitorCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand("monitor", "Live view of every run on the DDS domain");
  auto common = AddCommonOptions(cmd);
  auto f = std::make_shared<MonitorFlags>();
  cmd->add_option("--run", f->run, "Only this run id (default: every run)");
  cmd->add_option("--csv", f->csv, "Append one row per run and interval to this file");
  cmd->add_option("--duration", f->duration_s, "Stop after this many seconds (0 = until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--exit-when-done", f->exit_when_done,
                "Exit once a watched run has stopped (its learner published stop)");
  cmd->add_option("--interval", f->interval_s, "Seconds between updates")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  cmd->add_option("--http", f->http,
                  "Serve the live dashboard and /metrics at HOST:PORT (e.g. 127.0.0.1:8080; "
                  "docs/monitoring.md)");
  cmd->add_option("--http-token", f->http_token,
                  "File whose first line every HTTP request must carry (needed off loopback)");
  cmd->callback(
      [ctx, common, f] { ctx->action = [common, f] { return RunMonitor(*common, *f); }; });
}

}  // namespace skysep::cli
