// What a network is, without LibTorch: the architectures' names and kinds, the sizes every
// network shares, and NetSpec (what a network needs to be built and what its weights must
// match). networks.h builds the networks from it.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "proto/config.pb.h"

namespace skysep::nets {

inline constexpr int64_t kTokenDim = 8;  // x, y, vx, vy, v, sin d, cos d, track
inline constexpr int64_t kActionDim = 2;
inline constexpr int64_t kHeads = 3;
inline constexpr double kRelDistanceUnitM = 26479.0;  // the published code's unit (~26.5 km)
inline constexpr double kRelSpeedUnitMps = 50.0;
// rel-gru's state width: its networks within 2 % of the relative transformer's size.
inline constexpr int64_t kGruHidden = 16;

// What a network needs to be built; also checked when weights are loaded.
struct NetSpec {
  pb::Architecture architecture = pb::REL_FNN;
  int64_t obs_dim = 18;  // FNN input width (ignored by transformers)
  int64_t hidden = 256;
  // Normalisation of the transformers' inputs: abs_tokens mean/std (7 values each).
  std::vector<float> token_mean = std::vector<float>(7, 0.f);
  std::vector<float> token_std = std::vector<float>(7, 1.f);
  pb::LearnerConfig::Networks networks = pb::LearnerConfig::CLEAN;
  // The factors that turn a buffer action in [-1, 1] into the action the Q critics are trained
  // on: 1, 1 (clean); the environment's units (max heading change rad, max speed change m/s)
  // with atcenv networks, as the published code stores them (spec 7.6). Critics are queried
  // with the actor's [-1, 1] actions in both sets.
  std::array<float, 2> critic_train_action_scale{1.f, 1.f};
  pb::LearnerConfig::Attention attention = pb::LearnerConfig::DOT;
  int64_t attention_k = 0;  // 0 = every other aircraft
};

// "architecture=rel-fnn obs_dim=18 hidden=256" (+ " networks=atcenv", " attention=additive"):
// what weights and checkpoints must match (attention_k changes no weight: not part of it).
std::string DescribeSpec(const NetSpec& spec);

bool IsTransformer(pb::Architecture a);
// Transformers and rel-gru: inputs are raw tokens with a mask and query rows (NetInput).
bool ReadsTokens(pb::Architecture a);
const char* ArchitectureName(pb::Architecture a);
const char* NetworksName(pb::LearnerConfig::Networks n);  // "clean", "atcenv"

}  // namespace skysep::nets
