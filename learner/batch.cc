#include "learner/batch.h"

#include <vector>

#include "common/step_codec.h"

namespace skysep::learner {
namespace {

// Transitions as scenes plus per-aircraft actions and rewards.
struct Transitions {
  std::vector<sim::Scene> s, s2;
  std::vector<int> agents;  // empty for joint steps
  std::vector<float> action, reward;
  double version = 0;
};

TrainingBatch Assemble(const Transitions& t, const nets::Featurizer& f) {
  const bool rows = !t.agents.empty();
  const int64_t r = static_cast<int64_t>(t.reward.size());
  TrainingBatch out;
  out.batch.action = torch::from_blob(const_cast<float*>(t.action.data()), {r, 2}).clone();
  out.batch.reward = torch::from_blob(const_cast<float*>(t.reward.data()), {r, 1}).clone();
  out.batch.not_done = torch::ones({r, 1});
  out.batch.obs = rows ? f.OneAircraft(t.s, t.agents) : f.AllAircraft(t.s);
  out.batch.next_obs = rows ? f.OneAircraft(t.s2, t.agents) : f.AllAircraft(t.s2);
  out.mean_policy_version = t.s.empty() ? 0 : t.version / static_cast<double>(t.s.size());
  return out;
}

void AddRewardsAndActions(std::span<const float> act, std::span<const float> rw, int agent,
                          Transitions* t) {
  if (agent >= 0) {
    t->action.push_back(act[2 * agent]);
    t->action.push_back(act[2 * agent + 1]);
    t->reward.push_back(rw[agent]);
  } else {
    t->action.insert(t->action.end(), act.begin(), act.end());
    t->reward.insert(t->reward.end(), rw.begin(), rw.end());
  }
}

void Unpack(const pb::StepRecord& r, sim::Scene* s) {
  wire::UnpackScene({r.state().data(), static_cast<size_t>(r.state_size())}, s);
}

}  // namespace

TrainingBatch BatchFromWire(const pb::SampledBatch& w, const nets::Featurizer& featurizer) {
  const bool rows = w.batch_mode() == pb::AGENT_ROWS;
  const int count = w.states_size();
  Transitions t;
  t.s.resize(static_cast<size_t>(count));
  t.s2.resize(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    const pb::StepRecord& r = w.states(k);
    const int agent = rows ? w.agents(k) : -1;
    Unpack(r, &t.s[static_cast<size_t>(k)]);
    Unpack(w.next_states(k), &t.s2[static_cast<size_t>(k)]);
    t.version += static_cast<double>(r.policy_version());
    if (rows) t.agents.push_back(agent);
    AddRewardsAndActions({r.action().data(), static_cast<size_t>(r.action_size())},
                         {r.reward().data(), static_cast<size_t>(r.reward_size())}, agent, &t);
  }
  return Assemble(t, featurizer);
}

}  // namespace skysep::learner
