// A trained checkpoint as a BatchPolicy: the one LibTorch file of the Python package.
#include <torch/torch.h>

#include <cctype>
#include <filesystem>

#include <fmt/format.h>

#include "actor/torch_policy.h"
#include "common/error.h"
#include "common/nets/networks.h"
#include "common/sim/params.h"
#include "learner/checkpoint.h"
#include "python/policies.h"
#include "python/trained_policy.h"

namespace skysep::python {
namespace {

class TrainedBatchPolicy : public BatchPolicy, public TrainedPolicyInfo {
 public:
  TrainedBatchPolicy(const std::string& given, bool deterministic, uint64_t seed)
      : deterministic_(deterministic), seed_(seed) {
    path_ = given;
    if (std::filesystem::is_directory(path_)) path_ += std::string("/") + learner::kCheckpointFile;
    // Reads and checks the whole checkpoint now, so that a damaged file fails at load time.
    const learner::CheckpointMeta meta = learner::ReadCheckpointMeta(path_);
    config_ = meta.config;
    Bind(sim::ResolveEnvParams(config_.env()), /*engine=*/0);
    episodes_ = meta.counters.episodes;
    updates_ = meta.counters.updates;
  }

  void Act(VectorEngine& engine, double* actions) override {
    const std::string trained = nets::ArchitectureName(config_.learner().architecture());
    const std::string observed = ObservationName(engine.observation());
    if (trained != observed) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("policy '{}' was trained on the {} observation; the env publishes "
                              "{}: make it with observation=\"{}\"",
                              path_, trained, observed, trained));
    }
    if (config_.env().profile() != engine.params().profile) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("policy '{}' was trained on the {} profile, whose observations "
                              "differ from the env's {} profile: make it with profile=\"{}\"",
                              path_, sim::ProfileName(config_.env().profile()),
                              sim::ProfileName(engine.params().profile),
                              sim::ProfileName(config_.env().profile())));
    }
    if (bound_ != engine.id()) Bind(engine.params(), engine.id());
    const int e_count = engine.num_envs(), m = engine.max_aircraft();
    scenes_.resize(static_cast<size_t>(e_count));
    size_t rows = 0;
    for (int e = 0; e < e_count; ++e) {
      if (engine.episode_index(e) == 0) {
        throw Error(ErrorCode::kInvalidArgument,
                    "the environment has no scenario yet: call reset() first");
      }
      scenes_[e] = engine.env(e).scene();
      rows += static_cast<size_t>(scenes_[e].num_aircraft());
    }
    flat_.resize(2 * rows);
    policy_->ActBatch(scenes_, flat_);
    const double* a = flat_.data();
    for (int e = 0; e < e_count; ++e) {
      const int n = scenes_[e].num_aircraft();
      double* out = actions + static_cast<size_t>(e) * m * 2;
      std::copy_n(a, 2 * n, out);
      std::fill(out + 2 * n, out + 2 * m, 0.0);
      a += 2 * n;
    }
  }

  const pb::Config& config() const override { return config_; }
  const std::string& path() const override { return path_; }
  int64_t episodes() const override { return episodes_; }
  int64_t updates() const override { return updates_; }
  bool deterministic() const override { return deterministic_; }
  std::string architecture() const override {
    return nets::ArchitectureName(config_.learner().architecture());
  }
  std::string networks() const override {
    return config_.learner().networks() == pb::LearnerConfig::ATCENV ? "atcenv" : "clean";
  }
  std::string algorithm() const override {
    std::string a = pb::Algorithm_Name(config_.learner().algorithm());
    for (char& c : a) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return a;
  }

 private:
  // Builds the actor and its featurizer for scenes of `params`.
  void Bind(const sim::EnvParams& params, uint64_t engine) {
    loaded_ = learner::LoadActorFor(path_, params);
    torch::manual_seed(seed_);
    policy_ = std::make_unique<actor::TorchPolicy>(loaded_.actor, loaded_.featurizer.get(),
                                                   deterministic_);
    bound_ = engine;
  }

  std::string path_;
  bool deterministic_;
  uint64_t seed_;
  pb::Config config_;
  int64_t episodes_ = 0, updates_ = 0;
  learner::LoadedActor loaded_;
  std::unique_ptr<actor::TorchPolicy> policy_;
  uint64_t bound_ = 0;
  std::vector<sim::Scene> scenes_;
  std::vector<double> flat_;
};

}  // namespace

std::unique_ptr<BatchPolicy> LoadTrainedPolicy(const std::string& path, bool deterministic,
                                               uint64_t seed) {
  return std::make_unique<TrainedBatchPolicy>(path, deterministic, seed);
}

const TrainedPolicyInfo* AsTrained(const BatchPolicy& policy) {
  return dynamic_cast<const TrainedPolicyInfo*>(&policy);
}

}  // namespace skysep::python
