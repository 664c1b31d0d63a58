// The role openers over a recording bus: each opens only the graph's edges of its role, and
// together they open every edge. The DDS and in-memory buses run these same openers (the
// endpoint sets are one template), so both transports open the same endpoints per role.
#include "runtime/endpoints.h"

#include <set>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

namespace skysep::runtime {
namespace {

using Edge = std::tuple<std::string, std::string, bool>;  // role, topic, publishes

// An in-memory bus that records what is opened.
class RecordingBus {
 public:
  template <class M>
  using Out = InprocBus::Out<M>;
  template <class M>
  using In = InprocBus::In<M>;
  template <class M>
  std::unique_ptr<Out<M>> Writer(Role role, const Topic<M>& t, const std::string& sender,
                                 int rank = 0) {
    opened.insert({std::string(RoleName(role)), t.Name(rank), true});
    return bus_.Writer(role, t, sender, rank);
  }
  template <class M>
  std::unique_ptr<In<M>> Reader(Role role, const Topic<M>& t, int rank = 0) {
    opened.insert({std::string(RoleName(role)), t.Name(rank), false});
    return bus_.Reader(role, t, rank);
  }
  std::set<Edge> opened;

 private:
  InprocBus bus_;
};

TEST(EndpointsTest, TheRoleOpenersOpenEveryEdgeOfTheGraphAndNoOther) {
  RecordingBus bus;
  // Everything a run of two learner ranks can open: actor 0 recording trajectories, an actor
  // that does not, the replay, both ranks with their store, a monitor.
  auto a0 = OpenActor(bus, 0, /*trajectories=*/true);
  auto a1 = OpenActor(bus, 1, /*trajectories=*/false);
  auto r = OpenReplay(bus, /*num_learners=*/2);
  auto l0 = OpenLearner(bus, 0, /*statuses=*/true);
  auto l1 = OpenLearner(bus, 1, /*statuses=*/true);
  auto s0 = OpenLearnerStore(bus, 0);
  auto s1 = OpenLearnerStore(bus, 1);
  auto m = OpenMonitor(bus);
  std::set<Edge> graph;
  for (const TopicInfo& t : kTopics) {
    for (Role role : kRoles) {
      for (bool publish : {true, false}) {
        if (!(publish ? t.publishers : t.readers).Has(role)) continue;
        graph.insert({std::string(RoleName(role)), std::string(t.name), publish});
        if (t.per_rank)
          graph.insert({std::string(RoleName(role)), std::string(t.name) + "/1", publish});
      }
    }
  }
  EXPECT_EQ(bus.opened, graph);
  EXPECT_NE(a0.trajectories, nullptr);
  EXPECT_EQ(a1.trajectories, nullptr);
  ASSERT_EQ(r.rank_batches.size(), 1u);
  EXPECT_EQ(l1.episodes, nullptr) << "rank 0 alone reads the episode reports";
  EXPECT_NE(l0.replay_status, nullptr);
}

TEST(EndpointsTest, AnInprocBusDeliversWhatTheRoleOpenersWire) {
  InprocBus bus;
  auto actor = OpenActor(bus, 4, false);
  auto replay = OpenReplay(bus, 1);
  auto learner = OpenLearner(bus, 0, /*statuses=*/false);
  pb::StepBatch b;
  b.add_records()->set_actor_id(4);
  actor.steps->Publish(b);
  const auto got = replay.steps->Take(std::chrono::milliseconds(0));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].sender, "actor-4");
  pb::RunControl stop;
  stop.set_stop(true);
  learner.control->Publish(stop);
  EXPECT_EQ(actor.control->Take(std::chrono::milliseconds(0)).size(), 1u);
  EXPECT_EQ(replay.control->Take(std::chrono::milliseconds(0)).size(), 1u);
  EXPECT_EQ(learner.stop->Take(std::chrono::milliseconds(0)).size(), 1u);
  EXPECT_EQ(learner.replay_status, nullptr) << "no verdict in process: no status readers";
}

TEST(EndpointsTest, ABusRefusesARoleOutsideItsEdges) {
  InprocBus bus;
  EXPECT_THROW(bus.Writer(Role::kActor, kWeights, "actor-0"), Error);
  EXPECT_THROW(bus.Reader(Role::kMonitor, kSteps), Error);
}

}  // namespace
}  // namespace skysep::runtime
