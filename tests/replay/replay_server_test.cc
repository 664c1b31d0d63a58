// The replay server at its seam: fake topics, no DDS, no subprocess.
#include "replay/replay_server.h"

#include <unistd.h>

#include <filesystem>
#include <thread>
#include <optional>

#include <gtest/gtest.h>

#include "common/config.h"
#include "tests/testing/episodes.h"
#include "tests/testing/fakes.h"

namespace skysep::replay {
namespace {

using namespace std::chrono_literals;
using testing::EpisodeBatch;
using testing::QueueSubscriber;
using testing::RecordingPublisher;

pb::Config SmallConfig(double spi = 0) {
  pb::Config c = DefaultConfig();
  c.mutable_env()->set_num_aircraft(4);
  c.mutable_env()->set_episode_steps(10);
  c.mutable_actor()->set_num_envs(1);
  c.mutable_replay()->set_capacity_transitions(100000);
  c.mutable_replay()->set_min_size_transitions(8);
  c.mutable_replay()->set_samples_per_insert(spi);
  c.mutable_replay()->set_error_buffer(10);
  c.mutable_replay()->set_snapshot_every_s(0);
  return c;
}

// The options the replay process derives from `c` (runtime::PlanRun).
ReplayServerOptions Options(const pb::Config& c, const std::string& table, bool snapshots = true) {
  return {table, int64_t{c.actor().num_envs()} * c.env().num_aircraft(),
          snapshots ? c.replay().snapshot_every_s() : 0};
}

struct Fixture {
  explicit Fixture(const pb::Config& c)
      : config(c),
        service(c.replay(), wire::RunLimitsFor(c).record, 1, c.replay().samples_per_insert()),
        table(std::filesystem::temp_directory_path() /
              ("skysep_server_" + std::to_string(::getpid()) + ".skyrt")),
        server(&service, {&steps, &requests, &batches, &status, &permit, {}},
               Options(c, table.string())) {}
  ~Fixture() { std::filesystem::remove(table); }
  pb::Config config;
  QueueSubscriber<pb::StepBatch> steps;
  QueueSubscriber<pb::BatchRequest> requests;
  RecordingPublisher<pb::SampledBatch> batches;
  RecordingPublisher<pb::ReplayStatus> status;
  RecordingPublisher<pb::InsertPermit> permit;
  ReplayService service;
  std::filesystem::path table;
  ReplayServer server;
};

pb::BatchRequest Request(uint64_t id, int size) {
  pb::BatchRequest r;
  r.set_request_id(id);
  r.set_batch_mode(pb::AGENT_ROWS);
  r.set_batch_size(size);
  return r;
}

TEST(ReplayServerTest, LedgerCountsStoredAndRejectedRecordsPerSender) {
  Fixture f(SmallConfig());
  f.steps.Push(EpisodeBatch(0, 0), "actor-0");
  pb::StepBatch bad = EpisodeBatch(1, 0);
  bad.mutable_records(2)->set_num_aircraft(5);  // the wrong shape: dropped and counted
  f.steps.Push(bad, "actor-1");
  f.steps.senders_["actor-1"].gaps = 2;  // what the transport saw
  f.steps.senders_["actor-1"].duplicates = 1;
  f.server.Poll(0ms);
  // Without its step 2, actor-1's steps 1 and 2 are no transitions.
  EXPECT_EQ(f.service.Transitions(), (10 + 8) * 4);
  const pb::ReplayLedger l = f.server.Ledger();
  ASSERT_EQ(l.senders_size(), 2);
  EXPECT_EQ(l.senders(0).sender(), "actor-0");
  EXPECT_EQ(l.senders(0).records(), 11);
  EXPECT_EQ(l.senders(0).rejected_records(), 0);
  EXPECT_EQ(l.senders(1).records(), 10);
  EXPECT_EQ(l.senders(1).rejected_records(), 1);
  EXPECT_EQ(l.senders(1).gaps(), 2);
  EXPECT_EQ(l.senders(1).duplicates(), 1);
}

// A server takes a snapshot once replay.snapshot_every_s has passed; one made without
// snapshots (the in-process trainer's) writes the table only when told to.
TEST(ReplayServerTest, SnapshotsAreTakenWhenDueAndNeverWhenTurnedOff) {
  pb::Config c = SmallConfig();
  c.mutable_replay()->set_snapshot_every_s(0.05);
  Fixture f(c);
  f.steps.Push(EpisodeBatch(0, 0), "actor-0");
  f.server.Poll(0ms);
  EXPECT_FALSE(std::filesystem::exists(f.table));
  std::this_thread::sleep_for(100ms);
  f.server.Poll(0ms);
  EXPECT_TRUE(std::filesystem::exists(f.table));
  const std::filesystem::path off = f.table.string() + ".off";
  ReplayServer quiet(&f.service, {&f.steps, &f.requests, &f.batches, &f.status, &f.permit, {}},
                     Options(c, off.string(), /*snapshots=*/false));
  for (int k = 0; k < 3; ++k) {
    std::this_thread::sleep_for(60ms);
    quiet.Poll(0ms);
  }
  EXPECT_FALSE(std::filesystem::exists(off));
  EXPECT_TRUE(quiet.SaveTable("the run's end"));
  EXPECT_TRUE(std::filesystem::exists(off));
  std::filesystem::remove(off);
}

TEST(ReplayServerTest, PermitFollowsTheRateLimiter) {
  // 1 sample per inserted transition, 10 of slack: one episode (40 transitions) without
  // samples holds the actors back.
  Fixture f(SmallConfig(/*spi=*/1.0));
  ASSERT_EQ(f.permit.messages.size(), 1u);
  EXPECT_TRUE(f.permit.messages.back().accepting());
  f.steps.Push(EpisodeBatch(0, 0), "actor-0");
  f.server.Poll(0ms);
  ASSERT_EQ(f.permit.messages.size(), 2u);
  EXPECT_FALSE(f.permit.messages.back().accepting());
  f.server.Poll(0ms);
  EXPECT_EQ(f.permit.messages.size(), 2u) << "an unchanged permit is sent once a second only";
  f.requests.Push(Request(1, 32), "learner");
  ASSERT_EQ(f.server.Serve(0ms, std::atomic<bool>{true}), 1);
  f.server.Poll(0ms);
  EXPECT_TRUE(f.permit.messages.back().accepting());
}

TEST(ReplayServerTest, ServeAnswersEachRequestWithItsId) {
  Fixture f(SmallConfig());
  std::atomic<bool> stop{true};  // one try per request: the test cannot wait
  f.requests.Push(Request(7, 16), "learner");
  EXPECT_EQ(f.server.Serve(0ms, stop), 0) << "answered before min_size transitions";
  EXPECT_TRUE(f.batches.messages.empty());
  f.steps.Push(EpisodeBatch(0, 0), "actor-0");
  f.server.Poll(0ms);
  f.requests.Push(Request(8, 16), "learner");
  f.requests.Push(Request(9, 16), "learner");
  EXPECT_EQ(f.server.Serve(0ms, stop), 2);
  ASSERT_EQ(f.batches.messages.size(), 2u);
  EXPECT_EQ(f.batches.messages[0].request_id(), 8u);
  EXPECT_EQ(f.batches.messages[1].request_id(), 9u);
  for (const auto& b : f.batches.messages) {
    EXPECT_EQ(b.states_size(), 16);
    EXPECT_EQ(wire::CheckSampledBatch(b, "replay", wire::RunLimitsFor(f.config)), "");
  }
}

TEST(ReplayServerTest, DrainTakesWhatArrivesAfterTheStopAndSaves) {
  Fixture f(SmallConfig());
  f.steps.Push(EpisodeBatch(0, 0), "actor-0");
  f.steps.Push(EpisodeBatch(0, 1), "actor-0");
  f.server.Drain();
  EXPECT_EQ(f.service.Transitions(), 2 * 10 * 4);
  EXPECT_GE(f.steps.takes, 2) << "the drain ends after a quiet take";
  ASSERT_TRUE(f.server.SaveTable("test"));
  pb::Config c = SmallConfig();
  ReplayService restored(c.replay(), wire::RunLimitsFor(c).record, 1, 0);
  EXPECT_EQ(PrepareTable(&restored, f.table.string(), "/nonexistent", /*resume=*/true, false),
            2 * 10 * 4);
}

// The process's run: until the learner's stop on the control topic, then drain, ledger, save.
TEST(ReplayServerTest, RunStopsOnTheControlTopicThenDrainsWritesTheLedgerAndSaves) {
  Fixture f(SmallConfig());
  QueueSubscriber<pb::RunControl> control;
  f.steps.Push(EpisodeBatch(0, 0), "actor-0");
  pb::RunControl stop;
  stop.set_stop(true);
  control.Push(stop, "learner");
  std::optional<pb::ReplayLedger> written;
  EXPECT_TRUE(f.server.Run(&control, std::atomic<bool>{false},
                           [&](const pb::ReplayLedger& l) { written = l; }));
  ASSERT_TRUE(written.has_value());
  ASSERT_EQ(written->senders_size(), 1);
  EXPECT_EQ(written->senders(0).records(), 11);
  EXPECT_TRUE(std::filesystem::exists(f.table)) << "saved for a resume";
  pb::Config c = SmallConfig();
  ReplayService restored(c.replay(), wire::RunLimitsFor(c).record, 1, 0);
  EXPECT_EQ(PrepareTable(&restored, f.table.string(), "/nonexistent", true, false), 10 * 4);
}

TEST(ReplayServerTest, RunStopsOnTheProcesssStopRequestAndReportsAFailedSave) {
  pb::Config c = SmallConfig();
  Fixture f(c);
  QueueSubscriber<pb::RunControl> control;
  ReplayServer unsaveable(&f.service, {&f.steps, &f.requests, &f.batches, &f.status, &f.permit, {}},
                          Options(c, "/nonexistent/dir/table.skyrt"));
  int ledgers = 0;
  EXPECT_FALSE(unsaveable.Run(&control, std::atomic<bool>{true},
                              [&](const pb::ReplayLedger&) { ++ledgers; }));
  EXPECT_EQ(ledgers, 1) << "the ledger is written before the save is tried";
}

}  // namespace
}  // namespace skysep::replay
