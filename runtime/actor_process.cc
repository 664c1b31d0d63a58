#include <algorithm>
#include <chrono>
#include <functional>
#include <memory>

#include "actor/actor_runner.h"
#include "common/dds.h"
#include "common/log.h"
#include "common/rebinding_transport.h"
#include "common/stop.h"
#include "runtime/endpoints.h"
#include "runtime/processes.h"
#include "runtime/supervision.h"

namespace skysep::runtime {
namespace {

using namespace std::chrono_literals;

// An actor's DDS participant and its topics: what an ActorSession makes again to rejoin.
struct ActorBus {
  ActorBus(const pb::Config& c, const RunPlan& plan, uint32_t actor_id)
      : p(JoinRun(c, plan, Role::kActor)),
        bus(*p, c.run().run_id(), plan.limits),
        e(OpenActor(bus, actor_id, actor_id == 0 && c.actor().trajectory_every_episodes() > 0)) {}
  std::unique_ptr<dds::Participant> p;  // declared first: destroyed last
  DdsBus bus;
  ActorEndpoints<DdsBus> e;
};

// An actor process's place in the run: topics that outlive its DDS participant. A refused
// publish makes a new participant (Rejoin); step records are kept until the replay's permit
// acknowledges them and sent again after a rejoin or a lost match (Resync); episode reports
// are not (several processes read them): the learner counts what is lost. Holds itself in
// callbacks: neither copied nor moved.
class ActorSession {
 public:
  ActorSession(const pb::Config& c, const RunPlan& plan, uint32_t actor_id)
      : c_(c),
        plan_(plan),
        actor_id_(actor_id),
        me_(SenderName(Role::kActor, actor_id)),
        logger_(log::Get("actor")),
        bus_(std::make_unique<ActorBus>(c, plan, actor_id)) {
    Bind();
  }
  ActorSession(const ActorSession&) = delete;
  ActorSession& operator=(const ActorSession&) = delete;

  actor::ActorTopics Topics() {
    actor::ActorTopics t{&steps_,
                         &episodes_,
                         &weights_,
                         &permit_,
                         &control_,
                         &status_,
                         bus_->e.trajectories ? &trajectories_ : nullptr};
    t.rejoin = [this](const std::string&) { Rejoin(); };
    t.resync = [this] { Resync(); };
    t.steps_accepted = [this](uint64_t seq) { steps_.Acknowledge(seq); };
    t.steps_unacknowledged_for = [this] { return steps_.unacknowledged_for(); };
    return t;
  }
  const std::string& me() const { return me_; }

 private:
  void Refused(const std::string& why) {
    logger_->warn("publish refused ({}); joining the run again with a new DDS participant", why);
    Rejoin();
  }

  void Bind() {
    steps_.Bind(bus_->e.steps.get());
    episodes_.Bind(bus_->e.episodes.get());
    status_.Bind(bus_->e.status.get());
    if (bus_->e.trajectories) trajectories_.Bind(bus_->e.trajectories.get());
    weights_.Bind(bus_->e.weights.get());
    control_.Bind(bus_->e.control.get());
    permit_.Bind(bus_->e.permit.get());
  }

  // Sends again the step messages after the last one the replay accepted (its permits for 2 s:
  // the newest counts what the last messages before the loss brought), under their own
  // numbers: the replay sees neither a gap nor a duplicate.
  void Resync() {
    const uint64_t last = steps_.last_sequence();
    uint64_t accepted = 0;
    const auto until = std::chrono::steady_clock::now() + 2s;
    while (std::chrono::steady_clock::now() < until) {
      for (const auto& m : bus_->e.permit->Take(200ms)) {
        for (const auto& s : m.message.last_step_messages()) {
          if (s.sender() == me_) accepted = s.seq();
        }
      }
    }
    steps_.Acknowledge(accepted);
    const uint64_t first = steps_.first_kept_sequence();
    const uint64_t from = first == 0 ? last : std::max(accepted, first - 1);
    bus_->e.steps->writer().set_seq(from);
    const size_t again = steps_.PublishKept(from);
    logger_->info("the replay had step messages through {} of {}: {} sent again", accepted, last,
                  again);
  }

  void Rejoin() {
    const uint64_t last = steps_.last_sequence();
    bus_.reset();  // the old participant goes first: its peers see it leave
    bus_ = std::make_unique<ActorBus>(c_, plan_, actor_id_);
    bus_->e.steps->writer().AdvanceSequence(last);  // numbered on: comparable with the replay's
    Bind();
    if (!bus_->e.steps->WaitForReaders(1, 30s)) {
      logger_->warn("no replay reader matched the new participant within 30 s");
    }
    logger_->info("joined the run again");
    Resync();
  }

  static bool Stopped() { return stop::Requested(); }

  const pb::Config& c_;
  const RunPlan& plan_;
  const uint32_t actor_id_;
  const std::string me_;
  std::shared_ptr<spdlog::logger> logger_;
  std::unique_ptr<ActorBus> bus_;
  const std::function<void(const std::string&)> refused_ = [this](const std::string& why) {
    Refused(why);
  };
  RebindingPublisher<pb::StepBatch> steps_{/*keep=*/true, refused_, Stopped};
  RebindingPublisher<pb::EpisodeReport> episodes_{/*keep=*/false, refused_, Stopped};
  RebindingPublisher<pb::ActorStatus> status_{/*keep=*/false, refused_, Stopped};
  RebindingPublisher<pb::EpisodeTrajectory> trajectories_{/*keep=*/false, refused_, Stopped};
  RebindingSubscriber<pb::Weights> weights_;
  RebindingSubscriber<pb::RunControl> control_;
  RebindingSubscriber<pb::InsertPermit> permit_;
};

}  // namespace

int RunActorProcess(const pb::Config& c, uint32_t actor_id) {
  NameProcess("actor" + std::to_string(actor_id));
  const RunPlan plan = PlanRun(c);
  ActorSession session(c, plan, actor_id);
  actor::ActorRunner runner(c, actor_id, session.Topics(), stop::Flag());
  pb::ActorLedger ledger = runner.Run();
  ledger.set_actor_id(actor_id);
  WriteLedger(plan.paths, session.me() + "_ledger.txtpb", ledger);
  return EndWithin(kExitOk, kTeardownLimit, "actor");
}

}  // namespace skysep::runtime
