// The policy seam: what acts on a scene. Reference policies here; trained ones in the learner.
#pragma once

#include <span>

#include "common/sim/scene.h"

namespace skysep::sim {

// Chooses actions for every aircraft of a scene. Implementations are not thread-safe.
class Policy {
 public:
  virtual ~Policy() = default;
  // Called with each episode's initial scene before its first Act; policies with memory
  // across steps (MVP) reset it here.
  virtual void BeginEpisode(const Scene& scene) { (void)scene; }
  // Writes 2 values per aircraft, row-major: heading change and speed change in [-1, 1].
  virtual void Act(const Scene& scene, const Kinematics& kin, std::span<double> actions) = 0;
};

}  // namespace skysep::sim
