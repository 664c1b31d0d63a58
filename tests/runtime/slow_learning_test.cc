// Opt-in slow test (label `slow`, ~10 minutes on 2 cores): the relative FNN on the paper
// profile, trained with agent-row batches for 300 episodes, ends with fewer intrusions than the
// no-drift policy on the same scenarios. Run: ctest --test-dir build -L slow --output-on-failure
#include <filesystem>

#include <gtest/gtest.h>

#include "actor/evaluate.h"
#include "actor/torch_policy.h"
#include "common/config.h"
#include "common/log.h"
#include "common/sim/reference_policies.h"
#include "common/torch_runtime.h"
#include "learner/sac.h"
#include "runtime/inproc_trainer.h"

namespace skysep::runtime {
namespace {

TEST(SlowLearningTest, RelativeFnnBeatsNoDriftOnIntrusions) {
  SetTorchThreads(0);
  const auto dir =
      std::filesystem::temp_directory_path() / ("skysep_slow_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  pb::Config c = DefaultConfig();
  c.mutable_run()->set_out_dir(dir.string());
  c.mutable_run()->set_run_id("rel-fnn");
  c.mutable_run()->set_episodes(300);
  c.mutable_actor()->set_num_envs(4);
  c.mutable_learner()->set_architecture(pb::REL_FNN);
  c.mutable_learner()->set_batch_mode(pb::AGENT_ROWS);
  c.mutable_replay()->set_min_size_transitions(2048 * 4);
  InprocTrainer trainer(c, (dir / "rel-fnn").string(), false);
  trainer.Run(nullptr);

  // Evaluate on scenarios no training env saw (another seed), 50 episodes each.
  const sim::EnvParams params = sim::ResolveEnvParams(c.env());
  const uint64_t eval_seed = 777;
  sim::NoDriftPolicy straight;
  const auto base = actor::Evaluate(params, &straight, 50, eval_seed);
  const sim::Normalizer norm = sim::LoadNormalizer(c.env(), params);
  const nets::Featurizer feat(pb::REL_FNN, params, norm);
  actor::TorchPolicy learned(trainer.sac().actor(), &feat, /*deterministic=*/false);
  const auto trained = actor::Evaluate(params, &learned, 50, eval_seed);
  double a = 0, b = 0;
  for (const auto& e : base.episodes) a += e.intrusions / 50;
  for (const auto& e : trained.episodes) b += e.intrusions / 50;
  log::Get("test")->info("intrusions per aircraft and episode: no-drift {:.2f}, rel-fnn {:.2f}", a,
                         b);
  EXPECT_LT(b, a);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace skysep::runtime
