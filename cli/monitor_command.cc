// `skysep monitor`: a live view of every run on the DDS domain, from the status and episode
// topics (common/topics.h), optionally logged to CSV.
#include <chrono>
#include <csignal>
#include <deque>
#include <fstream>
#include <limits>
#include <iostream>
#include <map>
#include <set>

#include "cli/commands.h"
#include "cli/security.h"
#include "common/dds_transport.h"
#include "common/error.h"
#include "common/stop.h"
#include "common/topics.h"
#include "common/wire_checks.h"
#include "proto/wire.pb.h"

namespace skysep::cli {
namespace {

using namespace std::chrono_literals;

struct RunView {
  std::set<std::string> actors;
  std::deque<pb::EpisodeReport> recent;  // last 100 episodes
  int64_t episodes = 0;
  pb::ReplayStatus replay;
  pb::LearnerStatus learner;                 // rank 0's (the only one of a single learner)
  std::map<int, pb::LearnerStatus> ranks;    // data-parallel learners' ranks 1..
  bool has_replay = false, has_learner = false;
};

}  // namespace

void AddMonitorCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand("monitor", "Live view of every run on the DDS domain");
  auto common = AddCommonOptions(cmd);
  struct Flags {
    std::string run = "*";
    std::string csv;
    double duration_s = 0;
    double interval_s = 2;
    bool exit_when_done = false;
  };
  auto f = std::make_shared<Flags>();
  cmd->add_option("--run", f->run, "Only this run id (default: every run)");
  cmd->add_option("--csv", f->csv, "Append one row per run and interval to this file");
  cmd->add_option("--duration", f->duration_s, "Stop after this many seconds (0 = until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--exit-when-done", f->exit_when_done,
                "Exit once a watched run has stopped (its learner published stop)");
  cmd->add_option("--interval", f->interval_s, "Seconds between updates")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      const pb::Config c = Prepare(*common, {}, false);
      // With DDS Security, a monitor holds the credentials of the run it watches (or of a lab
      // CA), so "every run" needs a shared CA.
      if (f->run == "*" && c.transport().security() != pb::OFF &&
          c.transport().security_dir().empty()) {
        throw Error(ErrorCode::kInvalidArgument,
                    "--run '*' (every run) with DDS Security needs the runs' shared CA: give "
                    "--run ID (the run's own credentials, in run.out_dir/ID/security), set "
                    "transport.security_dir, or transport.security=off");
      }
      dds::Participant p(c.transport().domain_id(), c.transport().dds_config_file(),
                         dds::kDefaultMaxSampleBytes, RunCredentials(c, f->run, "monitor"));
      // The watched runs' configs are not known here: episodes are checked for what any run
      // allows (finite, from an actor, within the largest env and step counts).
      wire::RunLimits any_run;
      any_run.num_envs = 1024;
      any_run.record.episode_steps = std::numeric_limits<int32_t>::max();
      const dds::TopicLimits small = dds::kSmallMessages;
      dds::DdsSubscriber<pb::EpisodeReport> episodes(
          p, topics::kEpisodes, dds::TopicKind::kData, f->run, small,
          [any_run](const pb::EpisodeReport& m, std::string_view sender) {
            return wire::CheckEpisodeReport(m, sender, any_run);
          });
      dds::DdsSubscriber<pb::ReplayStatus> replay(p, topics::kReplayStatus, dds::TopicKind::kStatus,
                                                  f->run, small, &wire::CheckReplayStatus);
      dds::DdsSubscriber<pb::LearnerStatus> learner(p, topics::kLearnerStatus,
                                                    dds::TopicKind::kStatus, f->run, small,
                                                    &wire::CheckLearnerStatus);
      dds::DdsSubscriber<pb::RunControl> control(p, topics::kControl, dds::TopicKind::kLatest,
                                                 f->run, small, &wire::CheckRunControl);
      bool run_done = false;
      std::ofstream csv;
      if (!f->csv.empty()) {
        const bool fresh = !std::ifstream(f->csv).good();
        csv.open(f->csv, std::ios::app);
        if (!csv) throw Error(ErrorCode::kIo, "--csv = '" + f->csv + "': cannot write");
        if (fresh) {
          csv << "time_s,run,actors,episodes,reward_ao100,intrusions_ao100,drift_deg_ao100,"
                 "replay_transitions,inserts_per_s,samples_per_s,actor_wait_s,learner_updates,"
                 "updates_per_s,critic_loss,alpha,policy_lag,learner_wait_fraction\n";
        }
      }
      stop::InstallHandlers();
      std::map<std::string, RunView> runs;
      const auto start = std::chrono::steady_clock::now();
      auto next = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(f->interval_s));
      std::cout << "skysep monitor: domain " << c.transport().domain_id() << ", run "
                << (f->run == "*" ? "any" : f->run) << " (Ctrl-C to stop)\n";
      while (!stop::Requested()) {
        for (auto& e : episodes.Take(50ms)) {
          RunView& v = runs[e.run_id];
          v.actors.insert(e.sender);
          v.recent.push_back(e.message);
          if (v.recent.size() > 100) v.recent.pop_front();
          ++v.episodes;
        }
        for (auto& s : replay.Take(0ms)) {
          runs[s.run_id].replay = s.message;
          runs[s.run_id].has_replay = true;
        }
        for (auto& s : learner.Take(0ms)) {
          if (s.message.rank() > 0) {
            runs[s.run_id].ranks[s.message.rank()] = s.message;
            continue;
          }
          runs[s.run_id].learner = s.message;
          runs[s.run_id].has_learner = true;
        }
        for (auto& m : control.Take(0ms)) run_done = run_done || m.message.stop();
        const auto now = std::chrono::steady_clock::now();
        if (now < next && !run_done) continue;
        next = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(f->interval_s));
        const double t = std::chrono::duration<double>(now - start).count();
        for (const auto& [run, v] : runs) {
          double r = 0, in = 0, d = 0;
          for (const auto& e : v.recent) {
            r += e.reward() / static_cast<double>(v.recent.size());
            in += e.intrusions() / static_cast<double>(v.recent.size());
            d += e.drift_deg() / static_cast<double>(v.recent.size());
          }
          const auto& rs = v.replay;
          const auto& ls = v.learner;
          std::cout << fmt::format(
              "[{:7.1f}s] {} | {} actors, {} episodes, last {}: reward {:.2f} intrusions {:.2f} "
              "drift {:.1f} | replay {} transitions, {:.0f} in/s, {:.0f} out/s, actors held {:.1f} "
              "s | learner {} updates, {:.1f}/s, alpha {:.3g}, lag {:.0f}, waiting {:.0f}%\n",
              t, run, v.actors.size(), v.episodes, v.recent.size(), r, in, d, rs.transitions(),
              rs.inserts_per_s(), rs.samples_per_s(), rs.insert_wait_s(), ls.updates(),
              ls.updates_per_s(), ls.alpha(), ls.policy_lag(), 100 * ls.wait_fraction());
          if (ls.num_learners() > 1 || !v.ranks.empty()) {
            std::cout << fmt::format("           learner rank 0: in collectives {:.0f}% ({:.2f} MB/update)\n",
                                     100 * ls.collective_fraction(),
                                     ls.collective_bytes_per_update() / 1e6);
            for (const auto& [rank, st] : v.ranks) {
              std::cout << fmt::format(
                  "           learner rank {}: {} updates, {:.1f}/s, in collectives {:.0f}% ({:.2f} "
                  "MB/update), waiting for batches {:.0f}%\n",
                  rank, st.updates(), st.updates_per_s(), 100 * st.collective_fraction(),
                  st.collective_bytes_per_update() / 1e6, 100 * st.wait_fraction());
            }
          }
          if (csv) {
            csv << fmt::format("{:.1f},{},{},{},{:.6g},{:.6g},{:.6g},{},{:.6g},{:.6g},{:.6g},{},"
                               "{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n",
                               t, run, v.actors.size(), v.episodes, r, in, d, rs.transitions(),
                               rs.inserts_per_s(), rs.samples_per_s(), rs.insert_wait_s(),
                               ls.updates(), ls.updates_per_s(), ls.critic_loss(), ls.alpha(),
                               ls.policy_lag(), ls.wait_fraction());
            csv.flush();
          }
        }
        std::cout.flush();
        if (f->duration_s > 0 && t >= f->duration_s) break;
        if (f->exit_when_done && run_done) {
          std::cout << "skysep monitor: the run stopped\n";
          break;
        }
      }
      return 0;
    };
  });
}

}  // namespace skysep::cli
