// Policies by name (ParsePolicy), built for one env (BuildPolicy), and the rule that keeps a
// trained policy off its own training scenarios.
#include <algorithm>
#include <filesystem>

#include <fmt/format.h>
#include <torch/torch.h>

#include "actor/torch_policy.h"
#include "common/error.h"
#include "common/nets/featurize.h"
#include "common/seeds.h"
#include "common/sim/normalization.h"
#include "common/sim/reference_policies.h"
#include "common/sim/shield.h"
#include "evaluation/evaluation.h"
#include "learner/checkpoint.h"

namespace skysep::evaluation {
namespace {
class ReferenceEvalPolicy : public EvalPolicy {
 public:
  explicit ReferenceEvalPolicy(std::unique_ptr<sim::Policy> p) : p_(std::move(p)) {}
  sim::Policy* policy() override { return p_.get(); }

 private:
  std::unique_ptr<sim::Policy> p_;
};

class CheckpointEvalPolicy : public EvalPolicy {
 public:
  CheckpointEvalPolicy(const PolicySpec& spec, const sim::EnvParams& params, bool deterministic)
      : loaded_(
            learner::LoadActorFor(spec.checkpoint, params, spec.config.learner().attention_k())),
        policy_(std::make_unique<actor::TorchPolicy>(loaded_.actor, loaded_.featurizer.get(),
                                                     deterministic)) {}
  sim::Policy* policy() override { return policy_.get(); }

 private:
  learner::LoadedActor loaded_;
  std::unique_ptr<actor::TorchPolicy> policy_;
};

}  // namespace

PolicySpec ParsePolicy(const std::string& given) {
  // LABEL=POLICY names a policy for tables and plots.
  const size_t eq = given.find('=');
  if (eq != std::string::npos && given.find_first_of(":/") > eq) {
    if (eq == 0 || eq + 1 == given.size()) {
      throw Error(
          ErrorCode::kInvalidArgument,
          "--policy = '" + given + "': LABEL=POLICY needs both, as in rel-fnn=checkpoint:runs/r1");
    }
    PolicySpec spec = ParsePolicy(given.substr(eq + 1));
    spec.display = given.substr(0, eq);
    return spec;
  }
  const std::string& name = given;
  if (name.rfind("shield:", 0) == 0) {
    std::string inner = name.substr(std::string("shield:").size());
    double horizon = 120;
    // A trailing ":T" is the horizon when it is a number (a checkpoint path may hold colons).
    if (const size_t colon = inner.rfind(':'); colon != std::string::npos) {
      const std::string t = inner.substr(colon + 1);
      size_t used = 0;
      double v = 0;
      try {
        v = std::stod(t, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used > 0 && used == t.size() && inner.rfind("mvp", 0) != 0) {
        if (!(v > 0) || v > 3600) {
          throw Error(ErrorCode::kInvalidArgument,
                      fmt::format("--policy = '{}': the shield's horizon T = {} must be in (0, "
                                  "3600] seconds",
                                  name, t));
        }
        horizon = v;
        inner = inner.substr(0, colon);
      }
    }
    if (inner.empty() || inner.rfind("shield:", 0) == 0) {
      throw Error(ErrorCode::kInvalidArgument,
                  "--policy = '" + name + "': shield:POLICY[:T] needs one policy to shield");
    }
    PolicySpec spec = ParsePolicy(inner);
    spec.inner = inner;
    spec.name = name;
    spec.shield_s = horizon;
    spec.shield_mvp = kShieldMvp;
    return spec;
  }
  PolicySpec spec;
  spec.name = name;
  if (name.rfind("checkpoint:", 0) == 0) {
    std::string p = name.substr(std::string("checkpoint:").size());
    if (p.empty()) {
      throw Error(ErrorCode::kInvalidArgument,
                  "--policy = 'checkpoint:': name a run directory or a checkpoint file");
    }
    if (std::filesystem::is_directory(p)) p += std::string("/") + learner::kCheckpointFile;
    spec.trained = true;
    spec.checkpoint = p;
    spec.config = learner::ReadCheckpointMeta(p).config;
    return spec;
  }
  if (!sim::IsReferencePolicy(name)) {
    throw Error(ErrorCode::kInvalidArgument, "--policy = '" + name +
                                                 "': must be no-drift, random, mvp, mvp:SECONDS, "
                                                 "mvp:SECONDS:MARGIN, mvp:bluesky, "
                                                 "checkpoint:DIR or shield:POLICY[:T]");
  }
  return spec;
}

void SetAttentionK(int64_t k, std::vector<PolicySpec>* specs) {
  if (k < 0 || k > 4096) {
    throw Error(
        ErrorCode::kInvalidArgument,
        fmt::format("--attention-k = {}: must be in [0, 4096] (0 = every other aircraft)", k));
  }
  int applied = 0;
  for (auto& s : *specs) {
    if (!s.trained || !nets::ReadsTokens(s.config.learner().architecture())) continue;
    s.config.mutable_learner()->set_attention_k(static_cast<int32_t>(k));
    ++applied;
  }
  if (applied == 0) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("--attention-k = {}: no --policy is a trained transformer or rel-gru "
                            "(FNNs read env.num_neighbors aircraft)",
                            k));
  }
}

std::string PolicyLabel(const PolicySpec& spec, bool deterministic) {
  if (!spec.display.empty()) return spec.display;
  if (!spec.trained) return spec.name;
  return spec.name + (deterministic ? " (deterministic)" : " (stochastic)");
}

namespace {

// POLICY, shielded by the tuned MVP's detection and resolution.
class ShieldEvalPolicy : public EvalPolicy {
 public:
  ShieldEvalPolicy(std::unique_ptr<EvalPolicy> inner, const PolicySpec& spec,
                   const sim::EnvParams& params)
      : inner_(std::move(inner)) {
    const auto options = sim::ParseMvpName(spec.shield_mvp);
    SKYSEP_CHECK(options.has_value(), "the shield's MVP must be an MVP name");
    shield_ =
        std::make_unique<sim::ShieldPolicy>(params, inner_->policy(), *options, spec.shield_s);
  }
  sim::Policy* policy() override { return shield_.get(); }
  double override_share() const override {
    const sim::Shield& s = shield_->shield();
    return s.decisions() > 0 ? static_cast<double>(s.overridden()) / s.decisions() : 0.0;
  }

 private:
  std::unique_ptr<EvalPolicy> inner_;
  std::unique_ptr<sim::ShieldPolicy> shield_;
};

}  // namespace

std::unique_ptr<EvalPolicy> BuildPolicy(const PolicySpec& spec, const sim::EnvParams& params,
                                        uint64_t seed, bool deterministic) {
  if (spec.shield_s > 0) {
    PolicySpec bare = spec;
    bare.shield_s = 0;
    bare.name = spec.inner;
    return std::make_unique<ShieldEvalPolicy>(BuildPolicy(bare, params, seed, deterministic), spec,
                                              params);
  }
  if (!spec.trained) {
    return std::make_unique<ReferenceEvalPolicy>(sim::MakeReferencePolicy(spec.name, seed, params));
  }
  if (spec.config.env().profile() != params.profile) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("--policy {}: trained on the {} profile, whose observations differ "
                            "from the {} profile evaluated here; evaluate it with --profile {}",
                            spec.name, sim::ProfileName(spec.config.env().profile()),
                            sim::ProfileName(params.profile),
                            sim::ProfileName(spec.config.env().profile())));
  }
  torch::manual_seed(seed);
  return std::make_unique<CheckpointEvalPolicy>(spec, params, deterministic);
}

void RefuseTrainingScenarios(const std::vector<PolicySpec>& specs, const ScenarioSet& set) {
  if (!set.scenes.empty()) return;
  constexpr uint64_t kActorStride = seeds::Env(0, 1, 0);
  constexpr uint64_t kMaxActors = 1024;
  for (const PolicySpec& spec : specs) {
    if (!spec.trained) continue;
    const uint64_t train = spec.config.run().seed();
    const uint64_t envs = static_cast<uint64_t>(std::max(1, spec.config.actor().num_envs()));
    if (set.seed < train) continue;
    const uint64_t off = set.seed - train, actor = off / kActorStride, env = off % kActorStride;
    if (actor < kMaxActors && env < envs) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("--seed {}: the scenarios of stream {} are those {} trained on (env "
                              "{} of actor {} of its run, run.seed = {}); evaluate it on scenarios "
                              "it never saw: --seed 1000 (the held-out set) or 2000 (validation)",
                              set.seed, set.seed, PolicyLabel(spec, true), env, actor, train));
    }
  }
}

}  // namespace skysep::evaluation
