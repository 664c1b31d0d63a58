#include "common/blas_env.h"

#include <gtest/gtest.h>

namespace skysep {
namespace {

TEST(BlasEnvTest, PrescottOnAvx512CpuGetsSkylakeX) {
  const BlasEnvPlan p = PlanBlasEnvironment("Prescott", nullptr, nullptr, true, true);
  EXPECT_EQ(p.coretype, "SkylakeX");
  EXPECT_EQ(p.wait_policy, "PASSIVE");
}

TEST(BlasEnvTest, PrescottOnAvx2CpuGetsHaswell) {
  EXPECT_EQ(PlanBlasEnvironment("Prescott", nullptr, nullptr, false, true).coretype, "Haswell");
}

TEST(BlasEnvTest, UserSettingsAreRespected) {
  const BlasEnvPlan p = PlanBlasEnvironment("Prescott", "Haswell", "ACTIVE", true, true);
  EXPECT_TRUE(p.empty());
}

TEST(BlasEnvTest, CorrectKernelIsLeftAlone) {
  const BlasEnvPlan p = PlanBlasEnvironment("SkylakeX", nullptr, "PASSIVE", true, true);
  EXPECT_TRUE(p.empty());
}

TEST(BlasEnvTest, NonOpenBlasIsLeftAlone) {
  EXPECT_EQ(PlanBlasEnvironment("", nullptr, nullptr, true, true).coretype, "");
}

TEST(BlasEnvTest, OldCpuKeepsItsKernel) {
  EXPECT_EQ(PlanBlasEnvironment("Prescott", nullptr, nullptr, false, false).coretype, "");
}

}  // namespace
}  // namespace skysep
