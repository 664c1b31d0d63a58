#include "monitor/run_state.h"

#include <map>
#include <regex>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "actor/trajectory.h"
#include "common/sim/env.h"
#include "common/sim/params.h"
#include "common/wire_checks.h"

namespace skysep::monitor {
namespace {

using namespace std::chrono_literals;

const Clock::time_point t0 = Clock::now();

pb::EpisodeReport Episode(double reward, int64_t los = 0, double hours = 0) {
  pb::EpisodeReport e;
  e.set_reward(reward);
  e.set_intrusions(0.5);
  e.set_drift_deg(10);
  e.set_los_events(los);
  e.set_aircraft_hours(hours);
  e.set_min_separation_frac(hours > 0 ? 0.8 : 0);
  return e;
}

pb::LearnerStatus Learner(double wait, int64_t target = 0, int rank = 0, int num = 1) {
  pb::LearnerStatus s;
  s.set_updates(500);
  s.set_updates_per_s(12.5);
  s.set_wait_fraction(wait);
  s.set_rank(rank);
  s.set_num_learners(num);
  s.set_precision("fp32");
  s.set_episodes_target(target);
  return s;
}

pb::ReplayStatus Replay(int64_t transitions, int64_t min_size = 1000) {
  pb::ReplayStatus s;
  s.set_transitions(transitions);
  s.set_capacity_transitions(1000000);
  s.set_min_size_transitions(min_size);
  s.set_inserts_per_s(4000);
  s.set_samples_per_s(8000);
  s.set_samples_per_insert_target(2);
  s.set_inserted_transitions(transitions);
  return s;
}

pb::ActorStatus Actor(uint32_t id, double held) {
  pb::ActorStatus s;
  s.set_actor_id(id);
  s.set_num_envs(4);
  s.set_env_steps(1000);
  s.set_transitions_per_s(2000);
  s.set_held_fraction(held);
  return s;
}

TEST(BottleneckTest, EachVerdictFromTheFiguresBehindIt) {
  BottleneckInputs in;
  EXPECT_EQ(JudgeBottleneck(in).kind, "unknown");
  in.has_learner = in.has_replay = true;
  in.actors = 2;
  in.replay_transitions = 5000;
  in.replay_min_transitions = 1000;
  in.learner_wait_fraction = 0.02;
  in.actors_held_fraction = 0.6;
  const Verdict lb = JudgeBottleneck(in);
  EXPECT_EQ(lb.kind, "learner-bound");
  EXPECT_NE(lb.why.find("learner waiting for batches 2%"), std::string::npos) << lb.why;
  EXPECT_NE(lb.why.find("held back by the replay 60%"), std::string::npos) << lb.why;
  in.learner_wait_fraction = 0.7;
  in.actors_held_fraction = 0.01;
  EXPECT_EQ(JudgeBottleneck(in).kind, "actor-bound");
  in.replay_transitions = 500;  // below the start size: the learner waits for the fill
  EXPECT_EQ(JudgeBottleneck(in).kind, "filling");
  in.replay_transitions = 5000;
  in.learner_wait_fraction = 0.15;
  in.actors_held_fraction = 0.15;
  EXPECT_EQ(JudgeBottleneck(in).kind, "balanced");
}

TEST(MonitorStateTest, VerdictComesFromTheLiveProcessesOnly) {
  MonitorState s(t0);
  s.OnLearnerStatus("r", Learner(0.01), t0);
  s.OnReplayStatus("r", Replay(5000), t0);
  s.OnActorStatus("r", "actor-0", Actor(0, 0.5), t0);
  s.OnActorStatus("r", "actor-1", Actor(1, 0.7), t0);
  EXPECT_EQ(s.VerdictOf("r", 1.0).kind, "learner-bound");
  // Once every status is older than kSilentAfterS, nothing is known.
  EXPECT_EQ(s.VerdictOf("r", kSilentAfterS + 1).kind, "unknown");
  EXPECT_EQ(s.VerdictOf("nope", 1.0).kind, "unknown");
  s.OnStop("r");
  EXPECT_EQ(s.VerdictOf("r", 1.0).kind, "stopped");
}

TEST(MonitorStateTest, AProcessTurnsSilentAfterThreeSecondsWithoutAMessage) {
  MonitorState s(t0);
  s.OnActorStatus("r", "actor-0", Actor(0, 0), t0);
  s.OnActorStatus("r", "actor-1", Actor(1, 0), t0);
  s.OnActorStatus("r", "actor-1", Actor(1, 0), t0 + 4s);
  const std::string json = s.RunJson("r", 4.5, 0);
  EXPECT_NE(json.find("{\"name\":\"actor-0\",\"silent\":true"), std::string::npos) << json;
  EXPECT_NE(json.find("{\"name\":\"actor-1\",\"silent\":false"), std::string::npos) << json;
  EXPECT_NE(TerminalLine("r", *s.run("r"), s.VerdictOf("r", 4.5), 4.5).find("(1 silent)"),
            std::string::npos);
}

TEST(MonitorStateTest, EpisodesPastTheRunsLastAreNotCounted) {
  MonitorState s(t0);
  s.OnLearnerStatus("r", Learner(0, /*target=*/3), t0);
  for (int i = 0; i < 5; ++i) s.OnEpisode("r", "actor-0", Episode(-i), t0);
  EXPECT_EQ(s.run("r")->episodes_total, 3);
  EXPECT_EQ(s.run("r")->episodes_after_end, 2);
}

TEST(MonitorStateTest, RunJsonSendsOnlyTheEpisodesAfterSince) {
  MonitorState s(t0);
  s.OnEpisode("r", "actor-0", Episode(-1, 2, 4.0), t0 + 1s);
  s.OnEpisode("r", "actor-0", Episode(-3), t0 + 2s);
  const std::string all = s.RunJson("r", 3, 0);
  EXPECT_NE(all.find("\"episodes\":[[1,-1,0.5,10,0.5,0.8,1],[2,-3,0.5,10,null,null,2]]"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("\"last100\":{\"n\":2,\"reward\":-2,"), std::string::npos) << all;
  EXPECT_NE(s.RunJson("r", 3, 1).find("\"episodes\":[[2,"), std::string::npos);
  EXPECT_NE(s.RunJson("r", 3, 2).find("\"episodes\":[]"), std::string::npos);
  EXPECT_EQ(s.RunJson("other", 3, 0), "");
  EXPECT_EQ(s.RunsJson(), "{\"runs\":[\"r\"]}");
}

// Every sample line parses as Prometheus' text format, each family's samples follow its HELP
// and TYPE lines, and the values are the run's own counters.
TEST(MonitorStateTest, PrometheusTextParsesAndCarriesTheRunsCounters) {
  MonitorState s(t0);
  s.OnLearnerStatus("run-1", Learner(0.25), t0);
  s.OnLearnerStatus("run-1", Learner(0.5, 0, /*rank=*/1, /*num=*/2), t0);
  s.OnReplayStatus("run-1", Replay(123456), t0);
  s.OnActorStatus("run-1", "actor-0", Actor(0, 0.125), t0);
  s.OnEpisode("run-1", "actor-0", Episode(-2), t0);
  const std::string text = s.PrometheusText(1.0);
  const std::regex sample(R"(^([a-z_][a-z0-9_]*)\{((?:[a-z_]+="[^"\\]*",?)*)\} (\S+)$)");
  const std::regex meta(R"(^# (HELP|TYPE) ([a-z_][a-z0-9_]*) .+$)");
  std::map<std::string, double> values;
  std::set<std::string> typed, closed;
  std::string current;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_match(line, m, meta)) {
      if (m[1] == "TYPE") {
        ASSERT_TRUE(typed.insert(m[2]).second) << "two TYPE lines for " << m[2];
        if (!current.empty()) closed.insert(current);
        current = m[2];
      }
      continue;
    }
    ASSERT_TRUE(std::regex_match(line, m, sample)) << "not a sample line: " << line;
    ASSERT_EQ(m[1].str(), current) << "a sample outside its family: " << line;
    ASSERT_FALSE(closed.count(m[1])) << line;
    values[m[1].str() + "{" + m[2].str() + "}"] = std::stod(m[3].str());
  }
  EXPECT_EQ((values["skysep_replay_transitions{run=\"run-1\",role=\"replay\"}"]), 123456);
  EXPECT_EQ((values["skysep_learner_updates_total{run=\"run-1\",role=\"learner\",rank=\"0\"}"]),
            500);
  EXPECT_EQ((values["skysep_learner_wait_fraction{run=\"run-1\",role=\"learner\",rank=\"1\"}"]),
            0.5);
  EXPECT_EQ((values["skysep_actor_held_fraction{run=\"run-1\",role=\"actor\",sender=\"actor-0\"}"]),
            0.125);
  EXPECT_EQ((values["skysep_episodes_total{run=\"run-1\",role=\"actor\"}"]), 1);
  EXPECT_EQ((values["skysep_up{run=\"run-1\",role=\"replay\"}"]), 1);
  EXPECT_EQ(s.PrometheusText(10.0).find("skysep_up{run=\"run-1\",role=\"replay\"} 1"),
            std::string::npos);
}

// An actor's recorded episode passes the monitor's check and comes out as the view's JSON.
TEST(TrajectoryTest, ARecordedEpisodeIsCheckedAndDrawnAsJson) {
  pb::EnvConfig ec;
  ec.set_num_aircraft(5);
  ec.set_episode_steps(20);
  const sim::EnvParams params = sim::ResolveEnvParams(ec);
  sim::Env env(params, 3);
  env.Reset();
  std::vector<sim::Scene> states{env.scene()};
  std::vector<double> zero(10, 0.0);
  while (!env.done()) {
    env.Step(zero);
    states.push_back(env.scene());
  }
  pb::EpisodeTrajectory t = actor::MakeTrajectory(params, states, env.episode_metrics());
  t.set_actor_id(0);
  EXPECT_EQ(t.frames(), 21);
  EXPECT_EQ(t.xy_size(), 2 * 5 * 21);
  wire::RunLimits limits;
  limits.record.num_aircraft = 5;
  limits.record.episode_steps = 20;
  limits.dt_s = params.dt_s;
  EXPECT_EQ(wire::CheckEpisodeTrajectory(t, "actor-0", limits), "");
  EXPECT_NE(wire::CheckEpisodeTrajectory(t, "actor-1", limits), "");
  const std::string json = TrajectoryJson(t);
  EXPECT_NE(json.find("\"num_aircraft\":5,\"frames\":21"), std::string::npos)
      << json.substr(0, 200);
  EXPECT_EQ(json.find("nan"), std::string::npos);

  // A small limit keeps every stride-th frame and the last.
  const pb::EpisodeTrajectory small = actor::MakeTrajectory(
      params, states, env.episode_metrics(), 1024 + 8 * (t.airspace_xy_size() / 2 + 5) + 49 * 6);
  EXPECT_EQ(small.frames(), 5);  // states 0, 5, 10, 15, 20
  EXPECT_EQ(small.xy(small.xy_size() - 1), t.xy(t.xy_size() - 1));
  EXPECT_GT(small.dt_s(), params.dt_s);
}

TEST(TrajectoryTest, MalformedTrajectoriesAreRefusedWithTheField) {
  wire::RunLimits limits;
  limits.record.num_aircraft = 2;
  limits.record.episode_steps = 3;
  pb::EpisodeTrajectory t;
  t.set_num_aircraft(2);
  t.set_frames(2);
  t.set_dt_s(5);
  t.set_separation_m(9260);
  for (float v : {0.f, 0.f, 1e4f, 0.f, 0.f, 1e4f}) t.add_airspace_xy(v);
  for (int i = 0; i < 4; ++i) t.add_target_xy(1);
  for (int i = 0; i < 8; ++i) t.add_xy(2);
  t.set_conflict(std::string(4, '\0'));
  ASSERT_EQ(wire::CheckEpisodeTrajectory(t, "actor-0", limits), "");
  const auto with = [&](auto change) {
    pb::EpisodeTrajectory m = t;
    change(&m);
    return wire::CheckEpisodeTrajectory(m, "actor-0", limits);
  };
  EXPECT_NE(with([](auto* m) { m->set_num_aircraft(3); }).find("num_aircraft = 3"),
            std::string::npos);
  EXPECT_NE(with([](auto* m) { m->set_frames(5); }).find("frames = 5"), std::string::npos);
  EXPECT_NE(with([](auto* m) { m->add_xy(1); }).find("xy has 9 values"), std::string::npos);
  EXPECT_NE(with([](auto* m) { m->set_conflict(std::string(4, '\x02')); }).find("conflict holds 2"),
            std::string::npos);
  EXPECT_NE(
      with([](auto* m) { m->set_xy(0, std::numeric_limits<float>::quiet_NaN()); }).find("position"),
      std::string::npos);
  EXPECT_NE(with([](auto* m) { m->set_dt_s(-1); }).find("dt_s = -1"), std::string::npos);
  EXPECT_NE(with([](auto* m) { m->clear_airspace_xy(); }).find("airspace_xy has 0"),
            std::string::npos);
}

}  // namespace
}  // namespace skysep::monitor
