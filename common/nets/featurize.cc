#include "common/nets/featurize.h"

#include <algorithm>
#include <vector>

#include "common/error.h"

namespace skysep::nets {

sim::ObsView ViewOf(pb::Architecture a) {
  switch (a) {
    case pb::ABS_FNN:
      return sim::ObsView::kAbsFnn;
    case pb::REL_FNN:
      return sim::ObsView::kRelFnn;
    default:
      return sim::ObsView::kRelTokens;
  }
}

Featurizer::Featurizer(pb::Architecture architecture, const sim::EnvParams& params,
                       const sim::Normalizer& normalizer)
    : architecture_(architecture),
      params_(params),
      normalizer_(&normalizer),
      view_(ViewOf(architecture)),
      width_(sim::ObsWidth(view_, params)) {}

NetSpec Featurizer::Spec(int64_t hidden, pb::LearnerConfig::Networks networks) const {
  NetSpec s;
  s.architecture = architecture_;
  s.obs_dim = width_;
  s.hidden = hidden;
  s.networks = networks;
  if (networks == pb::LearnerConfig::ATCENV) {
    s.critic_train_action_scale = {static_cast<float>(params_.max_heading_change_rad),
                                   static_cast<float>(params_.max_speed_change_mps)};
  }
  const sim::ColumnScaling& tok = normalizer_->For(sim::ObsView::kAbsTokens);
  for (size_t c = 0; c < 7; ++c) {
    s.token_mean[c] = tok.mean[c];
    s.token_std[c] = 1.0f / tok.inv_std[c];
  }
  return s;
}

NetSpec Featurizer::Spec(const pb::LearnerConfig& learner) const {
  SKYSEP_CHECK(learner.architecture() == architecture_, "Featurizer::Spec: another architecture");
  NetSpec s = Spec(learner.hidden(), learner.networks());
  s.attention = learner.attention();
  s.attention_k = learner.attention_k();
  return s;
}

void Featurizer::set_nearest_keys(int64_t k) {
  SKYSEP_CHECK(k >= 0, "Featurizer::set_nearest_keys: k must be >= 0");
  nearest_k_ = ReadsTokens(architecture_) ? k : 0;
}

NetInput Featurizer::AllAircraft(std::span<const sim::Scene> scenes) const {
  return Build(scenes, {});
}

NetInput Featurizer::OneAircraft(std::span<const sim::Scene> scenes,
                                 std::span<const int> agents) const {
  SKYSEP_CHECK(agents.size() == scenes.size(), "one agent per scene");
  return Build(scenes, agents);
}

NetInput Featurizer::Build(std::span<const sim::Scene> scenes, std::span<const int> agents) const {
  const bool all = agents.empty();
  const int64_t b = static_cast<int64_t>(scenes.size());
  int64_t max_n = 0, rows = 0;
  for (const auto& s : scenes) {
    max_n = std::max<int64_t>(max_n, s.num_aircraft());
    rows += all ? s.num_aircraft() : 1;
  }
  sim::Kinematics kin;
  std::vector<float> buf;
  NetInput in;
  if (!ReadsTokens(architecture_)) {
    in.x = torch::empty({rows, width_});
    float* out = in.x.data_ptr<float>();
    for (int64_t k = 0; k < b; ++k) {
      const sim::Scene& s = scenes[static_cast<size_t>(k)];
      sim::ComputeKinematics(s, &kin);
      buf.resize(static_cast<size_t>(s.num_aircraft() * width_));
      sim::BuildObservation(view_, params_, s, kin, buf);
      if (all) {
        std::copy(buf.begin(), buf.end(), out);
        out += buf.size();
      } else {
        const int a = agents[static_cast<size_t>(k)];
        SKYSEP_CHECK(a >= 0 && a < s.num_aircraft(), "agent index out of range");
        std::copy_n(buf.begin() + a * width_, width_, out);
        out += width_;
      }
    }
    normalizer_->For(view_).Apply(std::span<float>(in.x.data_ptr<float>(), rows * width_));
    return in;
  }
  in.x = torch::zeros({b, max_n, kTokenDim});
  in.mask = torch::zeros({b, max_n}, torch::kBool);
  in.query = torch::empty({rows, 2}, torch::kInt64);
  float* x = in.x.data_ptr<float>();
  bool* mask = in.mask.data_ptr<bool>();
  int64_t* q = in.query.data_ptr<int64_t>();
  int64_t* near = nullptr;
  std::vector<int> found(static_cast<size_t>(nearest_k_));
  if (nearest_k_ > 0) {
    in.nearest = torch::empty({rows, nearest_k_}, torch::kInt64);
    near = in.nearest.data_ptr<int64_t>();
  }
  const auto add_row = [&](int64_t scene, int i) {
    *q++ = scene;
    *q++ = i;
    if (near == nullptr) return;
    kin.near.Nearest(i, static_cast<int>(nearest_k_), found.data());
    near = std::copy(found.begin(), found.end(), near);
  };
  for (int64_t k = 0; k < b; ++k) {
    const sim::Scene& s = scenes[static_cast<size_t>(k)];
    const int n = s.num_aircraft();
    sim::ComputeKinematics(s, &kin);
    sim::BuildObservation(sim::ObsView::kRelTokens, params_, s, kin,
                          std::span<float>(x + k * max_n * kTokenDim, n * kTokenDim));
    std::fill_n(mask + k * max_n, n, true);
    if (all) {
      for (int i = 0; i < n; ++i) add_row(k, i);
    } else {
      add_row(k, agents[static_cast<size_t>(k)]);
    }
  }
  return in;
}

}  // namespace skysep::nets
