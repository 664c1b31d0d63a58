#include "common/sim/normalization.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/sim/env.h"
#include "common/sim/reference_policies.h"
#include "tests/common/sim/sim_test_util.h"

namespace skysep::sim {
namespace {

using testing::Params;

TEST(NormalizationTest, BuiltinStatisticsLoadForBothProfiles) {
  for (pb::Profile profile : {pb::PAPER, pb::ATCENV}) {
    const EnvParams p = Params(profile);
    pb::EnvConfig env;
    env.set_profile(profile);
    const Normalizer n = LoadNormalizer(env, p);
    EXPECT_EQ(n.stats().profile(), profile);
    for (ObsView view : kAllObsViews) {
      EXPECT_EQ(static_cast<int>(n.For(view).mean.size()), ObsWidth(view, p));
    }
  }
}

TEST(NormalizationTest, AtcenvReproducesThePublishedScaling) {
  const EnvParams p = Params(pb::ATCENV);
  const Normalizer n(BuiltinNormStats(pb::ATCENV), p, "atcenv");
  const ColumnScaling& rel = n.For(ObsView::kRelFnn);
  std::vector<float> row(18, 0.f);
  row[0] = 225.00091f + 5.7999767f;  // v: one std above the mean
  row[3] = 12944.901f;               // DXr of n1
  row[15] = 15471.115f;              // distance: divided, not centred
  rel.Apply(row);
  EXPECT_NEAR(row[0], 1.0, 1e-4);
  EXPECT_NEAR(row[3], 1.0, 1e-6);
  EXPECT_NEAR(row[15], 1.0, 1e-6);
  // BasicAbs's overlapping slices: the y block is divided by std_x * std_y.
  const ColumnScaling& abs = n.For(ObsView::kAbsFnn);
  EXPECT_NEAR(1.0 / abs.inv_std[6], 31189.166 * 28351.772, 1e3);
  EXPECT_NEAR(1.0 / abs.inv_std[14], 59.218850 * 54.066704, 1e-2);
  EXPECT_FLOAT_EQ(abs.inv_std[0], 1.0f) << "sin drift stays raw";
  const ColumnScaling& tok = n.For(ObsView::kAbsTokens);
  EXPECT_NEAR(tok.mean[0], 1470.1619, 1e-3);
  EXPECT_NEAR(1.0 / tok.inv_std[1], 25824.775, 1e-2);
}

TEST(NormalizationTest, EstimatedStatisticsZScoreTheirOwnData) {
  const EnvParams p = Params(pb::PAPER);
  NormStatsEstimator est(p);
  Env env(p, 3);
  RandomPolicy policy(4);
  std::vector<double> a(40);
  std::vector<std::vector<float>> seen;
  for (int t = 0; t < 300; ++t) {
    if (t % 150 == 0) env.Reset();
    est.Add(env.scene(), env.kinematics());
    std::vector<float> obs(20 * 18);
    BuildObservation(ObsView::kRelFnn, p, env.scene(), env.kinematics(), obs);
    seen.push_back(obs);
    policy.Act(env.scene(), env.kinematics(), a);
    env.Step(a);
  }
  const Normalizer n(est.Finish(300, 3), p, "estimated");
  double sum = 0, sq = 0;
  for (auto& obs : seen) {
    n.For(ObsView::kRelFnn).Apply(obs);
    for (int r = 0; r < 20; ++r) {
      sum += obs[r * 18 + 7];  // n1.dist
      sq += obs[r * 18 + 7] * obs[r * 18 + 7];
    }
  }
  const double cnt = 300 * 20;
  EXPECT_NEAR(sum / cnt, 0.0, 1e-4);
  EXPECT_NEAR(sq / cnt, 1.0, 1e-3);
  const auto& track = n.stats().views(3);
  EXPECT_EQ(track.feature(7), "track");
  EXPECT_EQ(track.std(7), 1.0) << "the track angle stays raw";
}

std::string NormalizerError(const pb::NormStats& stats, pb::Profile profile) {
  try {
    Normalizer(stats, Params(profile), "f.txtpb");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kCorrupt);
    return e.what();
  }
  return "";
}

TEST(NormalizationTest, BadStatisticsAreRefusedWithTheReason) {
  pb::NormStats s = BuiltinNormStats(pb::PAPER);
  EXPECT_NE(NormalizerError(s, pb::ATCENV)
                .find("made for profile paper, but the run uses "
                      "profile atcenv"),
            std::string::npos);
  pb::NormStats v = s;
  v.set_version(9);
  EXPECT_NE(NormalizerError(v, pb::PAPER).find("version = 9"), std::string::npos);
  pb::NormStats z = s;
  z.mutable_views(1)->set_std(4, 0.0);
  EXPECT_NE(NormalizerError(z, pb::PAPER).find("rel_fnn.std[4] = 0: must be a float in"),
            std::string::npos);
  // Finite as a double, but 0 as a float (1/std infinite) or infinite as one.
  for (double bad : {1e-300, 1e-40, 1e39}) {
    pb::NormStats f = s;
    f.mutable_views(1)->set_std(2, bad);
    EXPECT_NE(NormalizerError(f, pb::PAPER).find("rel_fnn.std[2] = "), std::string::npos) << bad;
  }
  pb::NormStats big_mean = s;
  big_mean.mutable_views(1)->set_mean(0, 1e39);
  EXPECT_NE(
      NormalizerError(big_mean, pb::PAPER).find("rel_fnn.mean[0] = 1e+39: must be a finite float"),
      std::string::npos)
      << NormalizerError(big_mean, pb::PAPER);
  pb::NormStats w = s;
  w.mutable_views(0)->mutable_mean()->RemoveLast();
  EXPECT_NE(NormalizerError(w, pb::PAPER).find("view 'abs_fnn' has 18 means"), std::string::npos);
  pb::NormStats m = s;
  m.mutable_views()->RemoveLast();
  EXPECT_NE(NormalizerError(m, pb::PAPER).find("view 'rel_tokens' is missing"), std::string::npos);
}

TEST(NormalizationTest, FileRoundTrips) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("skysep_norm_" + std::to_string(::getpid()) + ".txtpb");
  WriteNormStatsFile(BuiltinNormStats(pb::PAPER), path.string());
  const pb::NormStats back = ReadNormStatsFile(path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(back.SerializeAsString(), BuiltinNormStats(pb::PAPER).SerializeAsString());
  EXPECT_THROW(ReadNormStatsFile("/nonexistent.txtpb"), Error);
}

}  // namespace
}  // namespace skysep::sim
