// Data-parallel learners over c10d/Gloo, two ranks as two threads of this process (loopback),
// meeting through the bus store over shared in-memory topics.
#include <cstdio>
#include <future>
#include <thread>

#include <gtest/gtest.h>

#include <filesystem>

#include "common/config.h"
#include "common/error.h"
#include "common/torch_runtime.h"
#include "learner/batch_source.h"
#include "learner/gloo_group.h"
#include "learner/learner_loop.h"
#include "learner/sac.h"
#include "replay/service.h"
#include "tests/testing/episodes.h"
#include "tests/testing/fakes.h"
#include "tests/common/nets/nets_test_util.h"
#include "tests/testing/store_bus.h"

namespace skysep::learner {
namespace {

using nets::testing::NetFixture;
using namespace std::chrono_literals;

// A rank's group with the bus its store uses; the bus (a base) outlives the group.
struct BusOwner {
  std::shared_ptr<testing::StoreBus> bus;
};
struct TestGroup : BusOwner, GlooGroup {
  TestGroup(std::shared_ptr<testing::StoreBus> b, int rank, std::chrono::milliseconds timeout)
      : BusOwner{b}, GlooGroup(testing::RankOfTwo(rank, timeout), b->Store(rank, 2, timeout)) {}
};

// Both ranks of a group, made concurrently (each waits for the other).
std::pair<std::unique_ptr<TestGroup>, std::unique_ptr<TestGroup>> Pair(
    std::chrono::milliseconds timeout = 30s) {
  auto bus = std::make_shared<testing::StoreBus>();
  auto one =
      std::async(std::launch::async, [&] { return std::make_unique<TestGroup>(bus, 1, timeout); });
  auto zero = std::make_unique<TestGroup>(bus, 0, timeout);
  return {std::move(zero), one.get()};
}

// Scenes [first, first + n) of a fixed set, their aircraft as rows; actions, rewards and the
// policy's noise are rows of one fixed table, so a shard is exactly a slice of the union.
Batch Scenes(const NetFixture& s, int first, int n) {
  std::vector<sim::Scene> a, b;
  for (int k = first; k < first + n; ++k) {
    a.push_back(s.Scene(10 + k));
    b.push_back(s.Scene(110 + k));
  }
  Batch batch;
  batch.obs = s.featurizer->AllAircraft(a);
  batch.next_obs = s.featurizer->AllAircraft(b);
  const int64_t per = batch.obs.rows() / n;
  torch::manual_seed(7);
  const auto action = torch::rand({per * 8, 2}) * 2 - 1;
  const auto reward = -torch::rand({per * 8, 1});
  const auto noise = torch::randn({2, per * 8, 2});
  batch.action = action.narrow(0, per * first, per * n).clone();
  batch.reward = reward.narrow(0, per * first, per * n).clone();
  // The policy's draws fixed per row too: a shard's are the union's rows.
  batch.noise_next = noise[0].narrow(0, per * first, per * n).clone();
  batch.noise_fresh = noise[1].narrow(0, per * first, per * n).clone();
  batch.not_done = torch::ones({per * n, 1});
  return batch;
}

double RelativeDifference(const std::vector<torch::Tensor>& a,
                          const std::vector<torch::Tensor>& b) {
  double diff = 0, norm = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    diff += (a[k] - b[k]).pow(2).sum().item<double>();
    norm += b[k].pow(2).sum().item<double>();
  }
  return std::sqrt(diff / norm);
}

TEST(DataParallelTest, BatchSharesSplitTheRemainderOverTheFirstRanks) {
  EXPECT_EQ(BatchShare(2048, 2, 0), 1024);
  EXPECT_EQ(BatchShare(2048, 2, 1), 1024);
  EXPECT_EQ(BatchShare(10, 3, 0), 4);
  EXPECT_EQ(BatchShare(10, 3, 1), 3);
  EXPECT_EQ(BatchShare(10, 3, 2), 3);
}

// Two ranks, each updating on its half of a batch, end with parameters equal to each other
// bit for bit, and equal (fp32, relative 1e-5) to one learner's that updated on the union.
TEST(DataParallelTest, TwoRanksOnHalvesMatchOneLearnerOnTheUnion) {
  for (const auto& [arch, algorithm] :
       {std::pair{pb::REL_FNN, pb::SAC_TWIN_Q}, std::pair{pb::REL_TRANSFORMER, pb::SAC_TWIN_Q},
        std::pair{pb::REL_TRANSFORMER, pb::SAC_VALUE}}) {
    SCOPED_TRACE(std::string(nets::ArchitectureName(arch)) + " " + pb::Algorithm_Name(algorithm));
    const NetFixture s(arch);
    pb::LearnerConfig c;
    c.set_algorithm(algorithm);
    const nets::PrecisionChoice fp32{false, "test"};
    torch::manual_seed(3);
    Sac alone(c, s.spec, fp32);
    const std::string start = alone.SaveToString();
    Sac r0(c, s.spec, fp32), r1(c, s.spec, fp32);
    r0.LoadFromString(start);
    r1.LoadFromString(start);
    auto [g0, g1] = Pair();
    r0.set_collective(g0.get());
    r1.set_collective(g1.get());
    constexpr int kUpdates = 5;
    const Batch all = Scenes(s, 0, 4), half0 = Scenes(s, 0, 2), half1 = Scenes(s, 2, 2);
    auto other = std::async(std::launch::async, [&] {
      for (int k = 0; k < kUpdates; ++k) r1.Update(half1);
    });
    UpdateMetrics m0, m;
    for (int k = 0; k < kUpdates; ++k) m0 = r0.Update(half0);
    other.get();
    for (int k = 0; k < kUpdates; ++k) m = alone.Update(all);
    EXPECT_EQ(r0.Checksums(), r1.Checksums());
    const double d = RelativeDifference(r0.AllParameters(), alone.AllParameters());
    EXPECT_LT(d, 1e-5);
    std::printf("%s, %s: two ranks vs one learner, relative difference %.3g\n",
                nets::ArchitectureName(arch), pb::Algorithm_Name(algorithm).c_str(), d);
    EXPECT_NEAR(m0.critic_loss, m.critic_loss, 1e-5 * std::abs(m.critic_loss));
    EXPECT_NEAR(m0.alpha, m.alpha, 1e-6);
    EXPECT_GT(g0->stats().calls, 2 * kUpdates - 1);
  }
}

// A rank that goes away fails the other's next collective (no hang), naming what failed; a
// rank that stays silent fails it after the timeout.
TEST(DataParallelTest, ALostRankFailsTheOthersCollectiveInsteadOfHangingIt) {
  auto [g0, g1] = Pair(3s);
  auto t = torch::ones({4});
  auto other = std::async(std::launch::async, [&, g = g1.get()] {
    auto u = torch::ones({4});
    g->AllReduceSum(u);
    return u;
  });
  g0->AllReduceSum(t);
  EXPECT_TRUE(torch::equal(t, torch::full({4}, 2.f)));
  EXPECT_TRUE(torch::equal(other.get(), torch::full({4}, 2.f)));
  // Rank 1 stays silent: rank 0 fails within the timeout.
  const auto t0 = std::chrono::steady_clock::now();
  try {
    g0->AllReduceSum(t);
    FAIL() << "the all-reduce did not fail";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
    EXPECT_NE(std::string(e.what()).find("rank 0/2"), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 20s);
  // Rank 1 never reports surviving it.
  EXPECT_EQ(g0->LostRanks(500ms), std::vector<int>{1});
}

// Two LearnerLoops, one per rank, on batches from one replay table (a stream each).
class TwoLoopsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SetTorchThreads(1);
    dir_ = std::filesystem::temp_directory_path() /
           ("skysep_dp_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    config_ = DefaultConfig();
    config_.mutable_run()->set_out_dir(dir_.string());
    config_.mutable_run()->set_run_id("dp");
    config_.mutable_env()->set_num_aircraft(4);
    config_.mutable_env()->set_episode_steps(10);
    auto* l = config_.mutable_learner();
    l->set_architecture(pb::REL_FNN);
    l->set_hidden(16);
    l->set_batch_mode(pb::AGENT_ROWS);
    l->set_batch_size(16);
    l->set_num_learners(2);
    l->set_publish_every_updates(1);
    l->set_checksum_every_updates(1);
    pb::ReplayConfig rc;
    rc.set_capacity_transitions(10000);
    rc.set_min_size_transitions(1);
    service_ = std::make_unique<replay::ReplayService>(rc, wire::RunLimitsFor(config_).record, 3,
                                                       rc.samples_per_insert());
    service_->InsertNow(testing::EpisodeBatch(0, 0));
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  testing::FakeBatchSource Source(int rank) {
    return testing::FakeBatchSource([this, rank] {
      return service_->Sample(pb::AGENT_ROWS, BatchShare(16, 2, rank), 0ms, rank);
    });
  }

  std::filesystem::path dir_;
  pb::Config config_;
  std::unique_ptr<replay::ReplayService> service_;
};

// Rank 0 sends its networks at start; both update in step; rank 0's vote stops both at the
// same update; only rank 0 publishes weights and writes the run directory.
TEST_F(TwoLoopsTest, RanksStartAlikeStepAlikeAndStopTogether) {
  auto [g0, g1] = Pair();
  auto src0 = Source(0), src1 = Source(1);
  testing::RecordingPublisher<pb::Weights> w0, w1;
  const std::string dir1 = (dir_ / "rank1").string();
  auto other = std::async(std::launch::async, [&, g = g1.get()] {
    LearnerOptions o;
    o.collective = g;
    pb::Config c1 = config_;
    c1.mutable_run()->set_seed(99);  // rank 0's networks replace its own
    LearnerLoop loop(c1, dir1, false, &src1, &w1, o);
    int steps = 0;
    while (loop.Step(0ms) == LearnerLoop::StepResult::kUpdated) ++steps;
    return std::make_tuple(steps, loop.updates(), loop.votes(), loop.sac().Checksums());
  });
  LearnerOptions o;
  o.collective = g0.get();
  LearnerLoop loop(config_, (dir_ / "dp").string(), false, &src0, &w0, o);
  for (int k = 0; k < 3; ++k) ASSERT_EQ(loop.Step(0ms), LearnerLoop::StepResult::kUpdated);
  EXPECT_EQ(loop.Step(0ms, StopVote::kDone), LearnerLoop::StepResult::kStop);
  const auto [steps, updates, votes, sums] = other.get();
  EXPECT_EQ(steps, 3);
  EXPECT_EQ(updates, 3);
  EXPECT_EQ(votes, (std::vector<StopVote>{StopVote::kDone, StopVote::kNone}));
  EXPECT_EQ(loop.votes(), votes);
  EXPECT_EQ(sums, loop.sac().Checksums());
  EXPECT_EQ(w0.messages.size(), 3u);
  EXPECT_TRUE(w1.messages.empty());
  EXPECT_TRUE(std::filesystem::exists(dir_ / "dp" / "episodes.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir1));
  // The status names the rank and the collectives' share.
  const pb::LearnerStatus st = loop.Status();
  EXPECT_EQ(st.num_learners(), 2);
  EXPECT_EQ(st.rank(), 0);
  EXPECT_GT(st.collective_bytes_per_update(), 0);
}

// Ranks whose networks drift apart (here: a different critic learning rate) stop at the next
// checksum with an error naming the first network that differs.
TEST_F(TwoLoopsTest, RanksThatDisagreeStopNamingTheFirstDifferingNetwork) {
  auto [g0, g1] = Pair();
  auto src0 = Source(0), src1 = Source(1);
  testing::RecordingPublisher<pb::Weights> w0, w1;
  const auto step_until_error = [](LearnerLoop* loop) -> std::string {
    try {
      for (int k = 0; k < 5; ++k) loop->Step(0ms);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  auto other = std::async(std::launch::async, [&, g = g1.get()] {
    LearnerOptions o;
    o.collective = g;
    pb::Config c1 = config_;
    c1.mutable_learner()->set_critic_lr(1e-2);
    LearnerLoop loop(c1, (dir_ / "rank1").string(), false, &src1, &w1, o);
    return step_until_error(&loop);
  });
  LearnerOptions o;
  o.collective = g0.get();
  LearnerLoop loop(config_, (dir_ / "dp").string(), false, &src0, &w0, o);
  const std::string e0 = step_until_error(&loop), e1 = other.get();
  EXPECT_NE(e0.find("learner ranks disagree after update 1: rank 1's q1 differs"),
            std::string::npos)
      << e0;
  EXPECT_NE(e1.find("rank 1's q1 differs"), std::string::npos) << e1;
}

// The attention schedule follows rank 0's episode count on every rank: only rank 0 hears the
// actors' episodes, yet both scale their encoder's learning rates alike at the same update (a
// rank on its own count would keep x1 and differ at the next checksum).
TEST_F(TwoLoopsTest, TheAttentionScheduleFollowsRankZerosEpisodesOnEveryRank) {
  auto* l = config_.mutable_learner();
  l->set_architecture(pb::REL_TRANSFORMER);
  l->set_attention_lr_decay_start_episode(1);
  l->set_attention_lr_decay_end_episode(3);
  l->set_attention_lr_final_scale(0);
  auto [g0, g1] = Pair();
  auto src0 = Source(0), src1 = Source(1);
  testing::RecordingPublisher<pb::Weights> w0, w1;
  auto other = std::async(std::launch::async, [&, g = g1.get()] {
    LearnerOptions o;
    o.collective = g;
    LearnerLoop loop(config_, (dir_ / "rank1").string(), false, &src1, &w1, o);
    std::vector<double> scales;
    while (loop.Step(0ms) == LearnerLoop::StepResult::kUpdated) {
      scales.push_back(loop.sac().encoder_lr_scale());
    }
    return std::make_pair(scales, loop.sac().Checksums());
  });
  LearnerOptions o;
  o.collective = g0.get();
  LearnerLoop loop(config_, (dir_ / "dp").string(), false, &src0, &w0, o);
  std::vector<double> scales;
  const auto step = [&] {
    ASSERT_EQ(loop.Step(0ms), LearnerLoop::StepResult::kUpdated);
    scales.push_back(loop.sac().encoder_lr_scale());
  };
  pb::EpisodeReport report;
  report.set_reward(-1);
  step();                        // episode count 0: x1
  for (int e = 0; e < 2; ++e) {  // 2: half way from 1 to 3
    report.set_episode(static_cast<uint64_t>(e));
    loop.OnEpisode(report);
  }
  step();
  for (int e = 2; e < 4; ++e) {  // 4: past the end, frozen
    report.set_episode(static_cast<uint64_t>(e));
    loop.OnEpisode(report);
  }
  step();
  step();
  EXPECT_EQ(loop.Step(0ms, StopVote::kDone), LearnerLoop::StepResult::kStop);
  const auto [scales1, sums1] = other.get();
  EXPECT_EQ(scales, (std::vector<double>{1, 0.5, 0, 0}));
  EXPECT_EQ(scales1, scales);
  EXPECT_EQ(sums1, loop.sac().Checksums());
}

}  // namespace
}  // namespace skysep::learner
