#include "runtime/bench_paths.h"

#include <chrono>
#include <vector>

#include "actor/actor_loop.h"
#include "common/error.h"
#include "common/nets/featurize.h"
#include "common/sim/normalization.h"
#include "common/transport.h"
#include "common/wire_checks.h"
#include "learner/batch.h"
#include "replay/service.h"

namespace skysep::runtime {
namespace {

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Discards what it is given: the actor's outputs while it is timed.
template <class M>
class NullPublisher : public Publisher<M> {
 public:
  void Publish(const M&) override {}
};

// Keeps what it is given: the actor's step batches, for the replay table of BatchPathMs.
template <class M>
class KeepingPublisher : public Publisher<M> {
 public:
  void Publish(const M& m) override { kept.push_back(m); }
  std::vector<M> kept;
};

}  // namespace

double BatchPathMs(const pb::Config& base, pb::Architecture a, pb::BatchMode mode, double seconds) {
  pb::Config config = base;
  config.mutable_learner()->set_architecture(a);
  KeepingPublisher<pb::StepBatch> steps;
  NullPublisher<pb::EpisodeReport> episodes;
  actor::ActorLoop loop(config, 0, &steps, &episodes);
  while (static_cast<int>(steps.kept.size()) * config.actor().num_envs() < 400) loop.Step();
  pb::ReplayConfig rc = config.replay();
  rc.set_capacity_transitions(int64_t{1000} * config.env().num_aircraft());
  rc.set_min_size_transitions(1);
  wire::RecordLimits limits;
  limits.num_aircraft = config.env().num_aircraft();
  limits.episode_steps = config.env().episode_steps();
  replay::ReplayService service(rc, limits, 3, /*samples_per_insert=*/0);  // unthrottled
  for (const auto& b : steps.kept) service.InsertNow(b);
  const sim::EnvParams params = sim::ResolveEnvParams(config.env());
  const sim::Normalizer normalizer = sim::LoadNormalizer(config.env(), params);
  const nets::Featurizer featurizer(a, params, normalizer);
  const auto once = [&] {
    const auto sampled =
        service.Sample(mode, config.learner().batch_size(), std::chrono::milliseconds(0));
    if (!sampled) throw Error(ErrorCode::kInternal, "bench: the replay table gave no sample");
    pb::SampledBatch decoded;
    decoded.ParseFromString(sampled->SerializeAsString());
    return learner::BatchFromWire(decoded, featurizer).batch.obs.rows();
  };
  once();
  int64_t n = 0;
  const double t0 = NowS();
  double t = t0;
  while (n < 3 || t - t0 < seconds) {
    once();
    ++n;
    t = NowS();
  }
  return (t - t0) / static_cast<double>(n) * 1e3;
}

double ActorStepMs(const pb::Config& base, pb::Architecture a, double seconds) {
  pb::Config config = base;
  config.mutable_learner()->set_architecture(a);
  NullPublisher<pb::StepBatch> steps;
  NullPublisher<pb::EpisodeReport> episodes;
  actor::ActorLoop loop(config, 0, &steps, &episodes);
  for (int k = 0; k < 5; ++k) loop.Step();
  int64_t n = 0;
  const double t0 = NowS();
  double t = t0;
  while (t - t0 < seconds) {
    loop.Step();
    ++n;
    t = NowS();
  }
  return (t - t0) / static_cast<double>(n) * 1e3;
}

}  // namespace skysep::runtime
