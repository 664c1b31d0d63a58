// Opt-in (label "slow", about 8 minutes on 2 cores each): two ways of training that must learn
// alike. The same config (rel-fnn, agent-row batches, the paper's ratio, 1 actor with 4 envs)
// trains twice: with --transport inproc and over DDS; and in one process with
// learner.precision fp32 and bf16. The per-episode rewards of the second half must match
// statistically (Welch's t, |t| < 3), and both runs must have improved on their first episodes.
// Run: ctest -L slow -R learning_match --output-on-failure
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/integration/test_domains.h"

namespace {

namespace fs = std::filesystem;

// The `reward` column of an episodes.csv (the two trainers log different other columns).
std::vector<double> Rewards(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  int col = 0;
  for (size_t p = 0, q;
       (q = line.find(',', p)) != std::string::npos && line.substr(p, q - p) != "reward"; p = q + 1)
    ++col;
  std::vector<double> r;
  while (std::getline(in, line)) {
    size_t p = 0;
    for (int k = 0; k < col; ++k) p = line.find(',', p) + 1;
    r.push_back(std::stod(line.substr(p)));
  }
  return r;
}

struct Stats {
  double mean, var;
  size_t n;
};
Stats Of(const std::vector<double>& v, size_t from, size_t to) {
  const double m =
      std::accumulate(v.begin() + from, v.begin() + to, 0.0) / static_cast<double>(to - from);
  double s = 0;
  for (size_t i = from; i < to; ++i) s += (v[i] - m) * (v[i] - m);
  return {m, s / static_cast<double>(to - from - 1), to - from};
}

int Train(const std::string& args) {
  const std::string cmd = std::string(SKYSEP_BINARY) + " train " + args + " 2>&1";
  std::printf("%s\n", cmd.c_str());
  return std::system(cmd.c_str());
}

constexpr int kEpisodes = 160;

// Trains `args_a` and `args_b` (each with its --run-id) into one temporary directory and
// compares their second halves.
void ExpectAlike(const std::string& tag, const std::string& args_a, const std::string& id_a,
                 const std::string& args_b, const std::string& id_b) {
  const fs::path dir =
      fs::temp_directory_path() / ("skysep_match_" + tag + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string common = " --episodes " + std::to_string(kEpisodes) +
                             " --log-level warn --set learner.batch_mode=agent_rows"
                             " --set actor.num_envs=4 --set run.out_dir=" +
                             dir.string();
  ASSERT_EQ(Train(args_a + " --run-id " + id_a + common), 0);
  ASSERT_EQ(Train(args_b + " --run-id " + id_b + common), 0);
  const auto a = Rewards(dir / id_a / "episodes.csv");
  const auto b = Rewards(dir / id_b / "episodes.csv");
  ASSERT_GE(a.size(), static_cast<size_t>(kEpisodes));
  ASSERT_GE(b.size(), static_cast<size_t>(kEpisodes));
  const Stats la = Of(a, kEpisodes / 2, kEpisodes), lb = Of(b, kEpisodes / 2, kEpisodes);
  const Stats fa = Of(a, 0, 20), fb = Of(b, 0, 20);
  const double t = (la.mean - lb.mean) / std::sqrt(la.var / la.n + lb.var / lb.n);
  std::printf(
      "reward, episodes %d-%d: %s %.3f (sd %.3f), %s %.3f (sd %.3f), Welch t = %.2f; "
      "first 20: %s %.3f, %s %.3f\n",
      kEpisodes / 2 + 1, kEpisodes, id_a.c_str(), la.mean, std::sqrt(la.var), id_b.c_str(), lb.mean,
      std::sqrt(lb.var), t, id_a.c_str(), fa.mean, id_b.c_str(), fb.mean);
  EXPECT_LT(std::abs(t), 3.0);
  EXPECT_GT(la.mean, fa.mean);
  EXPECT_GT(lb.mean, fb.mean);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

TEST(LearningMatchTest, DistributedAndInprocLearnAlike) {
  ExpectAlike("dds", "--transport inproc", "inproc",
              "--transport dds --actors 1 --set transport.domain_id=" +
                  std::to_string(skysep::testing::kDomainLearningMatch),
              "dds");
}

TEST(LearningMatchTest, Bf16AndFp32LearnAlike) {
  ExpectAlike("bf16", "--transport inproc --set learner.precision=fp32", "fp32",
              "--transport inproc --set learner.precision=bf16", "bf16");
}

}  // namespace
