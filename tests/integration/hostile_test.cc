// A hostile participant on a running default run's domain and partition: it sends every attack
// a stranger can send without credentials it does not have, and the run must finish with all
// its episodes, a checkpoint, and its real actors' records stored exactly once.
//
// With transport.security off, the message checks hold on their own; two attacks are left out
// there: a stop or plausible weights under the sender name "learner", which only authentication
// tells from the learner's own. With DDS Security on (the default), the stranger is not even
// matched.
#include <google/protobuf/text_format.h>

#include <chrono>
#include <climits>
#include <filesystem>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "common/dds.h"
#include "runtime/graph.h"
#include "proto/status.pb.h"
#include "proto/wire.pb.h"
#include "tests/integration/test_domains.h"
#include "tests/testing/util.h"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using skysep::dds::EnvelopeWriter;
using skysep::dds::TopicKind;
namespace pb = skysep::pb;
namespace runtime = skysep::runtime;

const pb::SenderLedger* Find(const pb::ReplayLedger& l, const std::string& who) {
  for (const auto& s : l.senders()) {
    if (s.sender() == who) return &s;
  }
  return nullptr;
}

template <class M>
M ReadText(const fs::path& p) {
  M m;
  EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(skysep::testing::ReadFile(p), &m)) << p;
  return m;
}

// One round of every attack, on the run `run` of the participant's domain.
class Attacker {
 public:
  Attacker(const skysep::dds::Participant& p, const std::string& run)
      : weights_learner_(p, runtime::kWeights.Name(), TopicKind::kLatest, run, "learner"),
        weights_mallory_(p, runtime::kWeights.Name(), TopicKind::kLatest, run, "mallory"),
        steps_(p, runtime::kSteps.Name(), TopicKind::kData, run, "actor-0"),
        steps_mallory_(p, runtime::kSteps.Name(), TopicKind::kData, run, "mallory"),
        requests_(p, runtime::kBatchRequests.Name(), TopicKind::kData, run, "learner"),
        batches_(p, runtime::kBatches.Name(), TopicKind::kData, run, "replay"),
        episodes_mallory_(p, runtime::kEpisodes.Name(), TopicKind::kData, run, "mallory"),
        episodes_actor_(p, runtime::kEpisodes.Name(), TopicKind::kData, run, "actor-0"),
        control_(p, runtime::kControl.Name(), TopicKind::kLatest, run, "mallory"),
        permit_(p, runtime::kPermit.Name(), TopicKind::kLatest, run, "mallory") {
    steps_.AdvanceSequence(~uint64_t{0} - 100);  // far ahead of the real actor-0's
  }

  // Both forged weights fail the same check (one counter, one log line per reader): the
  // impersonated learner's is sent only in the `last` round, so the stranger's is the one logged.
  void Round(bool oversized, bool last) {
    pb::Weights w;
    w.set_blob(std::string(1000, 'w'));
    w.set_version(5);
    weights_mallory_.Write(w, 1);  // not from the learner
    if (last) {
      w.set_version(~uint64_t{0});
      weights_learner_.Write(w, 1);  // a version far ahead
    }
    steps_.WriteBytes("\x0a\xff\xff\xff garbage step batch", 1);
    pb::StepBatch sb;
    pb::StepRecord* r = sb.add_records();
    r->set_actor_id(0);
    r->set_num_aircraft(99);
    steps_.Write(sb, 1);  // parses, but its record is not of this run
    if (oversized) steps_mallory_.WriteBytes(std::string(100 << 20, 'x'), 1);
    for (int size : {INT_MIN, INT_MAX, 0}) {
      pb::BatchRequest q;
      q.set_request_id(1);
      q.set_batch_size(size);
      requests_.Write(q, 1);
    }
    pb::SampledBatch empty;
    empty.set_request_id(1);
    batches_.Write(empty, 1);
    for (int k = 0; k < 60; ++k) {
      pb::EpisodeReport e;
      e.set_actor_id(0);
      e.set_episode(static_cast<uint64_t>(1000 + k));
      e.set_reward(-1);
      episodes_mallory_.Write(e, 1);
    }
    pb::EpisodeReport big;
    big.set_actor_id(0);
    big.set_reward(3e38);
    episodes_actor_.Write(big, 1);
    pb::RunControl stop;
    stop.set_stop(true);
    control_.Write(stop, 1);
    pb::InsertPermit no;
    no.set_accepting(false);
    permit_.Write(no, 1);
  }

  bool RunIsUp() const {
    return steps_.WaitForReaders(1, 0ms) && weights_learner_.WaitForReaders(2, 0ms) &&
           weights_mallory_.WaitForReaders(2, 0ms);
  }
  // Whether any of the run's readers matched any of this participant's writers.
  bool AnyoneMatched() const {
    for (const EnvelopeWriter* w : {&weights_learner_, &steps_, &requests_, &batches_,
                                    &episodes_actor_, &control_, &permit_}) {
      if (w->WaitForReaders(1, 0ms)) return true;
    }
    return false;
  }

 private:
  EnvelopeWriter weights_learner_, weights_mallory_, steps_, steps_mallory_, requests_, batches_,
      episodes_mallory_, episodes_actor_, control_, permit_;
};

// The small all-in-one run both tests attack.
std::string RunCommandLine(int domain, const fs::path& dir, const std::string& security) {
  return std::string(SKYSEP_BINARY) +
         " train --transport dds --actors 2 --run-id hostile --episodes 40 --log-level warn"
         " --set env.num_aircraft=6 --set env.episode_steps=40 --set actor.num_envs=2"
         " --set learner.batch_mode=agent_rows --set learner.batch_size=64 --set learner.hidden=32"
         " --set learner.update_every_env_steps=2 --set replay.min_size_transitions=240"
         " --set replay.error_buffer=5000 --set transport.domain_id=" +
         std::to_string(domain) + " --set transport.security=" + security +
         " --set run.out_dir=" + dir.string();
}

// The real actors' records, each stored exactly once, and the run complete.
void ExpectACompleteRun(const fs::path& r, const std::string& out) {
  EXPECT_EQ(skysep::testing::CountLines(r / "episodes.csv"), 1 + 40) << out;
  EXPECT_TRUE(fs::exists(r / "checkpoint.skyckpt"));
  const auto replay = ReadText<pb::ReplayLedger>(r / "replay_ledger.txtpb");
  for (int id : {0, 1}) {
    const std::string name = "actor-" + std::to_string(id);
    const auto actor = ReadText<pb::ActorLedger>(r / (name + "_ledger.txtpb"));
    const pb::SenderLedger* got = Find(replay, name);
    ASSERT_NE(got, nullptr) << name;
    EXPECT_GT(actor.records(), 0);
    EXPECT_EQ(got->records(), actor.records()) << name;
    EXPECT_EQ(got->duplicates(), 0) << name;
    EXPECT_EQ(got->gaps(), 0) << name;
  }
}

TEST(HostileParticipantTest, WithSecurityTheStrangerIsNeverMatched) {
  const fs::path dir =
      fs::temp_directory_path() / ("skysep_hostile_sec_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int domain = skysep::testing::kDomainRuntimeHostileSecure;
  skysep::testing::CommandResult result;
  std::thread run(
      [&] { result = skysep::testing::RunCommand(RunCommandLine(domain, dir, "sign"), 170); });
  bool ever_matched = false;
  {
    skysep::dds::Participant p(domain, "");
    Attacker attacker(p, "hostile");
    // Until the run has made its credentials and is under way, then on while it runs.
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (!fs::exists(dir / "hostile" / "episodes.csv") &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(100ms);
    }
    for (int k = 0; k < 50 && !ever_matched; ++k) {
      ever_matched = attacker.AnyoneMatched();
      attacker.Round(/*oversized=*/false, /*last=*/k == 49);
      std::this_thread::sleep_for(100ms);
    }
    run.join();
  }
  const std::string& out = result.output;
  ASSERT_EQ(result.exit_code, 0) << out;
  EXPECT_FALSE(ever_matched) << "an unauthenticated participant matched a secured run";
  EXPECT_EQ(out.find("dropped a message"), std::string::npos) << "nothing of it arrived:\n" << out;
  EXPECT_TRUE(fs::exists(dir / "hostile" / "security" / "learner.pem"));
  ExpectACompleteRun(dir / "hostile", out);
  fs::remove_all(dir);
}

TEST(HostileParticipantTest, MessageChecksHoldWithoutAuthentication) {
  const fs::path dir = fs::temp_directory_path() / ("skysep_hostile_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int domain = skysep::testing::kDomainRuntimeHostile;
  const std::string cmd = RunCommandLine(domain, dir, "off");
  skysep::testing::CommandResult result;
  std::thread run([&] { result = skysep::testing::RunCommand(cmd, 170); });
  {
    // The attacker's own limit is high so that its 100 MB sample leaves it; the run's
    // processes refuse it on arrival.
    skysep::dds::Participant p(domain, "", size_t{256} << 20);
    Attacker attacker(p, "hostile");
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (!attacker.RunIsUp() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(100ms);
    }
    EXPECT_TRUE(attacker.RunIsUp()) << "the run's replay and actors never matched";
    for (int k = 0; k < 5; ++k) {
      attacker.Round(/*oversized=*/k == 0, /*last=*/k == 4);
      std::this_thread::sleep_for(1s);
    }
    run.join();
  }
  const std::string& out = result.output;
  ASSERT_EQ(result.exit_code, 0) << out;
  EXPECT_NE(out.find("transport.security = off"), std::string::npos) << "no warning:\n" << out;
  // The first drop of each kind on each topic was logged, naming the sender and the reason.
  for (const char* said : {"skysep/weights: dropped a message from 'mallory'",
                           "skysep/steps: dropped a message from 'actor-0'",
                           "skysep/batch_requests: dropped a message from 'learner'",
                           "skysep/batches: dropped a message from 'replay'",
                           "skysep/episodes: dropped a message from 'mallory'",
                           "skysep/control: dropped a message from 'mallory'",
                           "skysep/permit: dropped a message from 'mallory'"}) {
    EXPECT_NE(out.find(said), std::string::npos) << said << "\n" << out;
  }
  ExpectACompleteRun(dir / "hostile", out);
  fs::remove_all(dir);
}

}  // namespace
