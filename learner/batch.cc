#include "learner/batch.h"

#include <vector>

namespace skysep::learner {

std::optional<SampledBatch> SampleBatch(const replay::SceneBuffer& buffer,
                                        const nets::Featurizer& featurizer, pb::BatchMode mode,
                                        int batch_size, sim::Rng* rng) {
  const bool rows = mode == pb::AGENT_ROWS;
  const auto refs = rows ? buffer.SampleAgentRows(batch_size, rng)
                         : buffer.SampleJointSteps(batch_size, rng);
  if (refs.empty()) return std::nullopt;
  const int n = buffer.num_aircraft();
  std::vector<sim::Scene> s(refs.size()), s2(refs.size());
  std::vector<int> agents;
  const int64_t r = rows ? static_cast<int64_t>(refs.size()) : static_cast<int64_t>(refs.size()) * n;
  SampledBatch out;
  out.batch.action = torch::empty({r, 2});
  out.batch.reward = torch::empty({r, 1});
  out.batch.not_done = torch::ones({r, 1});
  float* a = out.batch.action.data_ptr<float>();
  float* rew = out.batch.reward.data_ptr<float>();
  double version = 0;
  for (size_t k = 0; k < refs.size(); ++k) {
    const int64_t slot = refs[k].slot;
    buffer.ReadScene(slot, &s[k]);
    buffer.ReadNextScene(slot, &s2[k]);
    version += static_cast<double>(buffer.PolicyVersion(slot));
    const auto act = buffer.Action(slot);
    const auto rw = buffer.Reward(slot);
    if (rows) {
      const int i = refs[k].agent;
      agents.push_back(i);
      *a++ = act[2 * i];
      *a++ = act[2 * i + 1];
      *rew++ = rw[i];
    } else {
      a = std::copy(act.begin(), act.end(), a);
      rew = std::copy(rw.begin(), rw.end(), rew);
    }
  }
  out.batch.obs = rows ? featurizer.OneAircraft(s, agents) : featurizer.AllAircraft(s);
  out.batch.next_obs = rows ? featurizer.OneAircraft(s2, agents) : featurizer.AllAircraft(s2);
  out.mean_policy_version = version / static_cast<double>(refs.size());
  return out;
}

}  // namespace skysep::learner
