// One actor process's work: E scenarios stepped together, one batched policy inference over all
// their aircraft, step records and episode reports published through the transport seam, new
// weights picked up between steps. Not thread-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/sim/env.h"
#include "common/sim/normalization.h"
#include "common/sim/rng.h"
#include "common/sim/shield.h"
#include "common/transport.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"

namespace skysep::nets {
class Featurizer;
}  // namespace skysep::nets

namespace skysep::actor {

class TorchPolicy;

// Holds its network behind TorchPolicy (actor/torch_policy.h): this header includes no LibTorch.
class ActorLoop {
 public:
  // Env e uses seed EnvSeed(run.seed, actor_id, e); the policy's sampling seed is derived too.
  ActorLoop(const pb::Config& config, uint32_t actor_id, Publisher<pb::StepBatch>* steps,
            Publisher<pb::EpisodeReport>* episodes);
  ~ActorLoop();
  ActorLoop(const ActorLoop&) = delete;
  ActorLoop& operator=(const ActorLoop&) = delete;

  // Loads `w` unless it is the version in use. The newest arrival wins (the transport drops a
  // writer's repeated or old samples), so forged weights with a huge version cannot lock the
  // learner's out. Throws Error(kInvalidArgument) for a version above wire::kMaxWeightsVersion and
  // what nets::ImportActorWeights throws (another architecture, damaged, non-finite); the
  // weights in use then stay.
  void ApplyWeights(const pb::Weights& w);
  bool has_weights() const { return has_weights_; }
  uint32_t actor_id() const { return actor_id_; }
  int num_envs() const { return static_cast<int>(envs_.size()); }
  uint64_t policy_version() const { return version_; }

  // One step of every env; publishes their records (and, when the episodes end, the final
  // states and the episode reports), then starts new episodes.
  void Step();
  int64_t env_steps() const { return env_steps_; }
  int64_t episodes() const { return episodes_; }
  // Step batches and step records handed to the publisher (which returned normally).
  int64_t messages_published() const { return messages_published_; }
  int64_t records_published() const { return records_published_; }

  // Aircraft-steps the shield overrode and decided, all envs (0 without a shield).
  int64_t shield_overrides() const;
  int64_t shield_decisions() const;
  // Each env's RNG state from which its current episode was drawn, and a restart from such
  // states: each env draws that episode again, numbered `episode` (the single-process
  // trainer's resume, taken between episodes).
  const std::vector<sim::Rng::State>& EpisodeRngStates() const { return episode_rng_; }
  // Publishes env 0's next episode to `sink` (not owned), then one episode whenever at least
  // `every_episodes` of this actor's episodes have ended since the last; 0 = never.
  void set_trajectory_sink(Publisher<pb::EpisodeTrajectory>* sink, int every_episodes);
  void RestartEpisodes(const std::vector<sim::Rng::State>& states, uint64_t episode);

 private:
  pb::Config config_;
  uint32_t actor_id_;
  sim::EnvParams params_;
  std::unique_ptr<sim::Normalizer> normalizer_;
  std::unique_ptr<nets::Featurizer> featurizer_;
  std::unique_ptr<TorchPolicy> policy_;  // its network is the one weights load into
  std::vector<sim::Env> envs_;
  std::vector<sim::Shield> shields_;      // one per env with actor.shield_horizon_s > 0
  std::vector<int64_t> shield_at_start_;  // each shield's overrides when its episode began
  std::vector<uint64_t> episode_ids_;
  std::vector<sim::Rng::State> episode_rng_;
  Publisher<pb::StepBatch>* steps_;
  Publisher<pb::EpisodeReport>* episodes_out_;
  bool has_weights_ = false;
  uint64_t version_ = 0;
  int64_t env_steps_ = 0;
  int64_t episodes_ = 0;
  int64_t messages_published_ = 0;
  int64_t records_published_ = 0;
  Publisher<pb::EpisodeTrajectory>* trajectories_ = nullptr;
  int trajectory_every_ = 0;
  int64_t last_recorded_ = -1;
  std::vector<sim::Scene> recording_;  // env 0's states this episode, while recording

  void MaybeRecord();
  void BeginShield(size_t e);
  void PublishTrajectory(const sim::EpisodeMetrics& m);
};

}  // namespace skysep::actor
