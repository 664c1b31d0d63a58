#include "common/bottleneck.h"

#include <fmt/format.h>

namespace skysep {

Verdict JudgeBottleneck(const BottleneckInputs& in) {
  if (!in.has_learner || !in.has_replay || in.actors == 0) {
    return {"unknown", fmt::format("waiting for {}", !in.has_learner  ? "the learner's status"
                                                     : !in.has_replay ? "the replay's status"
                                                                      : "the actors' statuses")};
  }
  const std::string figures = fmt::format(
      "learner waiting for batches {:.0f}% of its time, actors held back by the "
      "replay {:.0f}% of theirs",
      100 * in.learner_wait_fraction, 100 * in.actors_held_fraction);
  if (in.replay_min_transitions > 0 && in.replay_transitions < in.replay_min_transitions &&
      in.learner_wait_fraction > 0.2) {
    return {"filling", fmt::format("the replay holds {} of the {} transitions the learner starts "
                                   "from; {}",
                                   in.replay_transitions, in.replay_min_transitions, figures)};
  }
  if (in.actors_held_fraction > 0.2 && in.learner_wait_fraction < 0.1) {
    return {"learner-bound", figures + ": more or faster learners would speed the run"};
  }
  if (in.learner_wait_fraction > 0.2 && in.actors_held_fraction < 0.1) {
    return {"actor-bound", figures + ": more actors (or envs per actor) would speed the run"};
  }
  return {"balanced", figures};
}

}  // namespace skysep
