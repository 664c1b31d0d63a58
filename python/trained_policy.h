// What a loaded checkpoint says about itself (Torch-free; the policy is in trained_policy.cc).
#pragma once

#include <cstdint>
#include <string>

#include "proto/config.pb.h"
#include "python/policies.h"

namespace skysep::python {

class TrainedPolicyInfo {
 public:
  virtual ~TrainedPolicyInfo() = default;
  virtual const pb::Config& config() const = 0;  // the config it was trained with
  virtual const std::string& path() const = 0;   // the checkpoint file
  virtual int64_t episodes() const = 0;          // episodes trained
  virtual int64_t updates() const = 0;           // SAC updates made
  virtual bool deterministic() const = 0;
  virtual std::string architecture() const = 0;  // "rel-fnn", ...
  virtual std::string networks() const = 0;      // "clean" or "atcenv"
  virtual std::string algorithm() const = 0;     // "sac_twin_q" or "sac_value"
};

// The info of a policy made by LoadTrainedPolicy; null for any other policy.
const TrainedPolicyInfo* AsTrained(const BatchPolicy& policy);

}  // namespace skysep::python
