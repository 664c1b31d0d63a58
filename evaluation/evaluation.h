// Evaluation of frozen policies on fixed scenario sets: the measures, policies built from their
// command-line names, paired comparisons and their table and JSON forms (eval, sweep and
// experiment's held-out comparison share them).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/sim/metrics.h"
#include "common/sim/params.h"
#include "common/sim/policy.h"
#include "common/sim/scene.h"
#include "common/stats.h"
#include "proto/config.pb.h"

namespace skysep::evaluation {

// A per-episode measure (sim::EpisodeMeasures, the table eval, sweep and the Python package share).
using EvalMeasure = sim::EpisodeMeasure;
inline const std::vector<EvalMeasure>& Measures() { return sim::EpisodeMeasures(); }

// A policy named on the command line: no-drift, random, mvp[:SECONDS] or checkpoint:DIR (a
// run directory or a checkpoint file), optionally as LABEL=POLICY to name it in tables, and
// shield:POLICY[:T] (common/sim/shield.h): POLICY with MVP's resolution for every aircraft
// heading for a loss of separation within T seconds (default 120).
struct PolicySpec {
  std::string name;
  bool trained = false;
  std::string checkpoint;  // the file, for trained policies
  pb::Config config;       // the checkpoint's config, for trained policies
  std::string display;     // a shorter label for tables (e.g. "rel-fnn-s1"); empty: the name
  double shield_s = 0;     // > 0: shielded with this horizon
  std::string shield_mvp;  // the MVP that detects and resolves for the shield
  std::string inner;       // the shielded policy's name
};
// The shield's MVP: the one tuned at 20 aircraft on the paper profile's validation set.
inline constexpr const char* kShieldMvp = "mvp:3600:1.15";
// --attention-k K: every trained transformer or rel-gru policy of `specs` reads its K nearest
// other aircraft (its config's learner.attention_k = K; 0 = all). Throws
// Error(kInvalidArgument) when K < 0 or none of them reads tokens.
void SetAttentionK(int64_t k, std::vector<PolicySpec>* specs);
// Throws Error(kInvalidArgument) for an unknown name and what reading a checkpoint throws.
PolicySpec ParsePolicy(const std::string& name);

// A policy built for one env: owns what it acts through.
class EvalPolicy {
 public:
  virtual ~EvalPolicy() = default;
  virtual sim::Policy* policy() = 0;
  // A shielded policy: the share of aircraft-steps the shield overrode so far; -1 otherwise.
  virtual double override_share() const { return -1; }
};
// `seed` seeds the policy's own draws (random, and stochastic checkpoints). Throws
// Error(kInvalidArgument) when a checkpoint's observations do not fit `params` (another
// profile).
std::unique_ptr<EvalPolicy> BuildPolicy(const PolicySpec& spec, const sim::EnvParams& params,
                                        uint64_t seed, bool deterministic);

// The label tables and JSON use: `display` when set, else the name, plus "(deterministic)" or
// "(stochastic)" for checkpoints.
std::string PolicyLabel(const PolicySpec& spec, bool deterministic);

// One fixed scenario set: `episodes` scenarios from the env stream of `seed`.
struct ScenarioSet {
  sim::EnvParams params;
  uint64_t seed = 1;
  int episodes = 100;
  // Imported scenarios (eval --scenarios): when not empty, the set is these, in order,
  // `episodes` is their count and `seed` seeds only the policies' own draws.
  std::vector<sim::Scene> scenes;
  std::string source;               // where they came from, for Describe
  std::string origin = "imported";  // how they came: "imported" (files), "generated" (stress)
  std::string Describe() const;     // "seed 1, 500 scenarios, paper profile, 20 aircraft, ..."
};

struct PolicyRun {
  std::string label;
  std::vector<sim::EpisodeMetrics> episodes;
  double agent_steps_per_s = 0;
  double override_share = -1;  // shielded policies: aircraft-steps overridden / decided
};

// A generated set's scenario stream (its seed) must not be one a trained policy of `specs`
// trained on: env e of actor a of a run with run.seed S steps stream S + a x 1000003 + e
// (common/seeds.h), for e below its actor.num_envs and any a below 1024. Throws
// Error(kInvalidArgument) naming the policy, the stream and the held-out and validation seeds.
// EvaluatePolicies checks it; imported scenes are not a stream and pass.
void RefuseTrainingScenarios(const std::vector<PolicySpec>& specs, const ScenarioSet& set);

// Wraps the policy built for one evaluation (stress.h's conditions): the wrapper acts through
// `inner`, which outlives it.
using PolicyWrap = std::function<std::unique_ptr<sim::Policy>(sim::Policy* inner)>;

// Runs every policy on the same scenarios, logging progress; with `wrap`, each policy acts
// through its wrapper. Throws what BuildPolicy throws.
std::vector<PolicyRun> EvaluatePolicies(const std::vector<PolicySpec>& specs,
                                        const ScenarioSet& set, bool deterministic,
                                        const std::string& logger_name,
                                        const PolicyWrap& wrap = {});

// The per-episode values of one measure.
std::vector<double> Values(const PolicyRun& run, const EvalMeasure& m);

// One paired difference: mean over scenarios of policy - against, with its 95 % t interval.
struct PairedDiff {
  std::string policy, against, measure;
  MeanInterval diff;
};
// Every policy after the first against the first, for every measure.
std::vector<PairedDiff> PairAgainstFirst(const std::vector<PolicyRun>& runs);

// eval's outputs. One policy: the table and JSON object eval always printed, with the new
// measures added; several: a table per policy side by side, then the paired differences;
// JSON {"scenarios", "interval", "policies": [...], "paired": [...]}.
std::string EvalTable(const ScenarioSet& set, const std::vector<PolicyRun>& runs);
// With `per_episode`, each policy also lists every scenario's measures in order
// ("per_episode": [EpisodeJson, ...]).
std::string EvalJson(const ScenarioSet& set, const std::vector<PolicyRun>& runs,
                     bool per_episode = false);

// One episode's measures as a JSON object: aircraft, steps, every Measures() key, los_events,
// min_separation_m (the keys of the Python package's episode_metrics()).
std::string EpisodeJson(const sim::EpisodeMetrics& e);

// scenario,policy,<every Measures() key>,aircraft,los_events,min_separation_m: one row per
// policy and scenario (index in the set, 0-based), full precision, so that paired intervals
// can be recomputed from the file.
std::string ScenarioRowsCsv(const std::vector<PolicyRun>& runs);

// policy,measure,mean,sem,ci_low,ci_high (t interval over scenarios), one row per policy and
// measure: what `report` reads back from an experiment's held-out comparison.
std::string HeldoutCsv(const std::vector<PolicyRun>& runs);

// A JSON number, or null when not finite.
std::string JsonNumber(double v);

}  // namespace skysep::evaluation
