// One wiring for both transports: what each role opens on the run's bus, whichever bus it is.
// A bus (DdsBus: a DDS participant; InprocBus: the queues of one process) opens a typed topic
// of the run graph for a role, refusing what the graph does not give the role; OpenActor,
// OpenReplay, OpenLearner (with OpenLearnerStore) and OpenMonitor open a role's endpoints on
// any bus, so the processes, the in-process trainer and their tests open the same ones.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/dds_transport.h"
#include "common/inproc_transport.h"
#include "common/wire_checks.h"
#include "proto/status.pb.h"
#include "proto/wire.pb.h"
#include "runtime/bus.h"
#include "runtime/graph.h"

namespace skysep::runtime {

// Each topic's content check (common/wire_checks.h), given the run's limits.
dds::Validator<pb::StepBatch> CheckOf(const Topic<pb::StepBatch>&, const wire::RunLimits& l);
dds::Validator<pb::EpisodeReport> CheckOf(const Topic<pb::EpisodeReport>&,
                                          const wire::RunLimits& l);
dds::Validator<pb::Weights> CheckOf(const Topic<pb::Weights>&, const wire::RunLimits& l);
dds::Validator<pb::BatchRequest> CheckOf(const Topic<pb::BatchRequest>&, const wire::RunLimits& l);
dds::Validator<pb::SampledBatch> CheckOf(const Topic<pb::SampledBatch>&, const wire::RunLimits& l);
dds::Validator<pb::RunControl> CheckOf(const Topic<pb::RunControl>&, const wire::RunLimits& l);
dds::Validator<pb::InsertPermit> CheckOf(const Topic<pb::InsertPermit>&, const wire::RunLimits& l);
dds::Validator<pb::ReplayStatus> CheckOf(const Topic<pb::ReplayStatus>&, const wire::RunLimits& l);
dds::Validator<pb::LearnerStatus> CheckOf(const Topic<pb::LearnerStatus>&,
                                          const wire::RunLimits& l);
dds::Validator<pb::ActorStatus> CheckOf(const Topic<pb::ActorStatus>&, const wire::RunLimits& l);
dds::Validator<pb::EpisodeTrajectory> CheckOf(const Topic<pb::EpisodeTrajectory>&,
                                              const wire::RunLimits& l);
dds::Validator<pb::StoreRequest> CheckOf(const Topic<pb::StoreRequest>&, const wire::RunLimits& l);
dds::Validator<pb::StoreReply> CheckOf(const Topic<pb::StoreReply>&, const wire::RunLimits& l);

// The run's DDS bus as one participant sees it: every reader checks what it takes against the
// run's limits (`limits`; a monitor of every run passes what any run allows).
class DdsBus {
 public:
  template <class M>
  using Out = dds::DdsPublisher<M>;
  template <class M>
  using In = dds::DdsSubscriber<M>;

  DdsBus(const dds::Participant& p, std::string run_id, wire::RunLimits limits)
      : p_(p), run_id_(std::move(run_id)), limits_(limits) {}

  template <class M>
  std::unique_ptr<Out<M>> Writer(Role role, const Topic<M>& t, const std::string& sender,
                                 int rank = 0) {
    return OpenWriter(p_, role, t, run_id_, sender, rank);
  }
  template <class M>
  std::unique_ptr<In<M>> Reader(Role role, const Topic<M>& t, int rank = 0) {
    return OpenReader(p_, role, t, run_id_, CheckOf(t, limits_), rank);
  }

 private:
  const dds::Participant& p_;
  std::string run_id_;
  wire::RunLimits limits_;
};

// The run's bus inside one process: a queue per topic, made on first use. No checks (writer
// and reader are the same program). Single-threaded, as inproc::Topic.
class InprocBus {
 public:
  template <class M>
  using Out = typename inproc::Topic<M>::Writer;
  template <class M>
  using In = typename inproc::Topic<M>::Reader;

  template <class M>
  std::unique_ptr<Out<M>> Writer(Role role, const Topic<M>& t, const std::string& sender,
                                 int rank = 0) {
    RequireEdge(role, t.info, /*publish=*/true);
    return Queue(t, rank).MakeWriter(sender);
  }
  template <class M>
  std::unique_ptr<In<M>> Reader(Role role, const Topic<M>& t, int rank = 0) {
    RequireEdge(role, t.info, /*publish=*/false);
    return Queue(t, rank).MakeReader();
  }
  // The topic's queue (for a callback on each publish).
  template <class M>
  inproc::Topic<M>& Queue(const Topic<M>& t, int rank = 0) {
    std::shared_ptr<void>& q = queues_[t.Name(rank)];
    if (!q) q = std::make_shared<inproc::Topic<M>>();
    return *static_cast<inproc::Topic<M>*>(q.get());
  }

 private:
  std::map<std::string, std::shared_ptr<void>> queues_;  // by topic name; outlive the endpoints
};

// An actor's endpoints (the trajectories only for actor 0 when it records them).
template <class Bus>
struct ActorEndpoints {
  std::unique_ptr<typename Bus::template Out<pb::StepBatch>> steps;
  std::unique_ptr<typename Bus::template Out<pb::EpisodeReport>> episodes;
  std::unique_ptr<typename Bus::template In<pb::Weights>> weights;
  std::unique_ptr<typename Bus::template In<pb::RunControl>> control;
  std::unique_ptr<typename Bus::template In<pb::InsertPermit>> permit;
  std::unique_ptr<typename Bus::template Out<pb::ActorStatus>> status;
  std::unique_ptr<typename Bus::template Out<pb::EpisodeTrajectory>> trajectories;
};
template <class Bus>
ActorEndpoints<Bus> OpenActor(Bus& bus, uint32_t actor_id, bool trajectories) {
  constexpr Role kMe = Role::kActor;
  const std::string me = SenderName(kMe, actor_id);
  ActorEndpoints<Bus> e;
  e.steps = bus.Writer(kMe, kSteps, me);
  e.episodes = bus.Writer(kMe, kEpisodes, me);
  e.weights = bus.Reader(kMe, kWeights);
  e.control = bus.Reader(kMe, kControl);
  e.permit = bus.Reader(kMe, kPermit);
  e.status = bus.Writer(kMe, kActorStatus, me);
  if (trajectories) e.trajectories = bus.Writer(kMe, kTrajectories, me);
  return e;
}

// The replay's endpoints; `num_learners` > 1: a batches topic for each rank R >= 1 too.
template <class Bus>
struct ReplayEndpoints {
  std::unique_ptr<typename Bus::template In<pb::StepBatch>> steps;
  std::unique_ptr<typename Bus::template In<pb::BatchRequest>> requests;
  std::unique_ptr<typename Bus::template Out<pb::SampledBatch>> batches;
  std::vector<std::unique_ptr<typename Bus::template Out<pb::SampledBatch>>> rank_batches;
  std::unique_ptr<typename Bus::template Out<pb::ReplayStatus>> status;
  std::unique_ptr<typename Bus::template In<pb::RunControl>> control;
  std::unique_ptr<typename Bus::template Out<pb::InsertPermit>> permit;
};
template <class Bus>
ReplayEndpoints<Bus> OpenReplay(Bus& bus, int num_learners) {
  constexpr Role kMe = Role::kReplay;
  const std::string me = SenderName(kMe);
  ReplayEndpoints<Bus> e;
  e.steps = bus.Reader(kMe, kSteps);
  e.requests = bus.Reader(kMe, kBatchRequests);
  e.batches = bus.Writer(kMe, kBatches, me);
  for (int r = 1; r < num_learners; ++r) e.rank_batches.push_back(bus.Writer(kMe, kBatches, me, r));
  e.status = bus.Writer(kMe, kReplayStatus, me);
  e.control = bus.Reader(kMe, kControl);
  e.permit = bus.Writer(kMe, kPermit, me);
  return e;
}

// A learner rank's endpoints. Rank 0 (the run's learner) alone reads the episode reports, and
// with `statuses` the replay's and actors' statuses (the verdict on its progress line, which a
// process run gives); every rank reads the control topic (a stop) and its own batches.
template <class Bus>
struct LearnerEndpoints {
  std::unique_ptr<typename Bus::template Out<pb::Weights>> weights;
  std::unique_ptr<typename Bus::template Out<pb::RunControl>> control;
  std::unique_ptr<typename Bus::template Out<pb::LearnerStatus>> status;
  std::unique_ptr<typename Bus::template In<pb::RunControl>> stop;
  std::unique_ptr<typename Bus::template Out<pb::BatchRequest>> requests;
  std::unique_ptr<typename Bus::template In<pb::SampledBatch>> batches;
  std::unique_ptr<typename Bus::template In<pb::EpisodeReport>> episodes;      // rank 0
  std::unique_ptr<typename Bus::template In<pb::ReplayStatus>> replay_status;  // rank 0
  std::unique_ptr<typename Bus::template In<pb::ActorStatus>> actor_status;    // rank 0
};
template <class Bus>
LearnerEndpoints<Bus> OpenLearner(Bus& bus, int rank, bool statuses) {
  constexpr Role kMe = Role::kLearner;
  const std::string me = SenderName(kMe);
  LearnerEndpoints<Bus> e;
  e.weights = bus.Writer(kMe, kWeights, me);
  e.control = bus.Writer(kMe, kControl, me);
  e.status = bus.Writer(kMe, kLearnerStatus, me);
  e.stop = bus.Reader(kMe, kControl);
  e.requests = bus.Writer(kMe, kBatchRequests, me);
  e.batches = bus.Reader(kMe, kBatches, rank);
  if (rank == 0) e.episodes = bus.Reader(kMe, kEpisodes);
  if (rank == 0 && statuses) {
    e.replay_status = bus.Reader(kMe, kReplayStatus);
    e.actor_status = bus.Reader(kMe, kActorStatus);
  }
  return e;
}

// The data-parallel learner group's store (learner/bus_store.h): rank 0 answers, the others ask.
template <class Bus>
struct LearnerStoreEndpoints {
  std::unique_ptr<typename Bus::template In<pb::StoreRequest>> requests_in;  // rank 0
  std::unique_ptr<typename Bus::template Out<pb::StoreReply>> replies_out;   // rank 0
  std::unique_ptr<typename Bus::template Out<pb::StoreRequest>> requests_out;
  std::unique_ptr<typename Bus::template In<pb::StoreReply>> replies_in;
};
template <class Bus>
LearnerStoreEndpoints<Bus> OpenLearnerStore(Bus& bus, int rank) {
  constexpr Role kMe = Role::kLearner;
  const std::string me = SenderName(kMe);
  LearnerStoreEndpoints<Bus> e;
  if (rank == 0) {
    e.requests_in = bus.Reader(kMe, kLearnerStore);
    e.replies_out = bus.Writer(kMe, kLearnerStoreReply, me);
  } else {
    e.requests_out = bus.Writer(kMe, kLearnerStore, me);
    e.replies_in = bus.Reader(kMe, kLearnerStoreReply);
  }
  return e;
}

// A monitor's endpoints: it only reads.
template <class Bus>
struct MonitorEndpoints {
  std::unique_ptr<typename Bus::template In<pb::EpisodeReport>> episodes;
  std::unique_ptr<typename Bus::template In<pb::ReplayStatus>> replay_status;
  std::unique_ptr<typename Bus::template In<pb::LearnerStatus>> learner_status;
  std::unique_ptr<typename Bus::template In<pb::ActorStatus>> actor_status;
  std::unique_ptr<typename Bus::template In<pb::EpisodeTrajectory>> trajectories;
  std::unique_ptr<typename Bus::template In<pb::RunControl>> control;
};
template <class Bus>
MonitorEndpoints<Bus> OpenMonitor(Bus& bus) {
  constexpr Role kMe = Role::kMonitor;
  MonitorEndpoints<Bus> e;
  e.episodes = bus.Reader(kMe, kEpisodes);
  e.replay_status = bus.Reader(kMe, kReplayStatus);
  e.learner_status = bus.Reader(kMe, kLearnerStatus);
  e.actor_status = bus.Reader(kMe, kActorStatus);
  e.trajectories = bus.Reader(kMe, kTrajectories);
  e.control = bus.Reader(kMe, kControl);
  return e;
}

}  // namespace skysep::runtime
