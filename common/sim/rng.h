// Deterministic random numbers, identical on every platform: xoshiro256++ seeded by splitmix64,
// with its own uniform and normal transforms (the standard library's distributions are
// implementation-defined). Not thread-safe; one per env or policy.
#pragma once

#include <cmath>
#include <cstdint>

#include "common/seeds.h"

namespace skysep::sim {

class Rng {
 public:
  explicit Rng(uint64_t seed) { Seed(seed); }

  void Seed(uint64_t seed) {
    for (auto& s : s_) s = SplitMix(&seed);
    has_spare_ = false;
  }

  uint64_t Next() {
    const uint64_t result = Rotl(s_[0] + s_[3], 23) + s_[0];
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  // The full state, to save and restore (checkpoints).
  struct State {
    uint64_t s[4];
    double spare;
    bool has_spare;
  };
  State GetState() const { return {{s_[0], s_[1], s_[2], s_[3]}, spare_, has_spare_}; }
  void SetState(const State& st) {
    for (int i = 0; i < 4; ++i) s_[i] = st.s[i];
    spare_ = st.spare;
    has_spare_ = st.has_spare;
  }

  // Uniform in [0, 1), 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

  // Standard normal (Marsaglia's polar method).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * Uniform() - 1.0;
      v = 2.0 * Uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double m = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * m;
    has_spare_ = true;
    return u * m;
  }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static uint64_t SplitMix(uint64_t* x) {
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  uint64_t s_[4];
  double spare_ = 0;
  bool has_spare_ = false;
};

// Seed of env `env_id` of actor `actor_id` under the run's master seed (common/seeds.h).
inline uint64_t EnvSeed(uint64_t seed, uint64_t actor_id, uint64_t env_id) {
  return seeds::Env(seed, actor_id, env_id);
}

}  // namespace skysep::sim
