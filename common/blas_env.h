// Fast linear algebra without the user knowing: the OpenBLAS kernel and OpenMP wait policy are
// read when those libraries load, so they must be in the environment before the process starts.
#pragma once

#include <string>

namespace skysep {

// The kernel OpenBLAS runs ("SkylakeX", "Haswell", "Prescott", ...), or "" when the BLAS in
// use is not OpenBLAS.
std::string BlasCoreName();

// What EnsureFastBlasEnvironment would add to the environment, as "NAME=value" pairs; empty
// when nothing needs to change. Exposed for tests.
struct BlasEnvPlan {
  std::string coretype;     // value for OPENBLAS_CORETYPE, or "" to leave it
  std::string wait_policy;  // value for OMP_WAIT_POLICY, or "" to leave it
  bool empty() const { return coretype.empty() && wait_policy.empty(); }
};
// `core` is the active kernel; a variable the user set (non-null) is always respected.
BlasEnvPlan PlanBlasEnvironment(const std::string& core, const char* user_coretype,
                                const char* user_wait_policy, bool cpu_avx512, bool cpu_avx2);

// Call first thing in main. When OpenBLAS runs a kernel weaker than the CPU supports (0.3.21
// does not know recent CPUs and falls back to Prescott), or OMP_WAIT_POLICY is unset (spinning
// OpenMP threads make a shared-core update ~12x slower), sets OPENBLAS_CORETYPE and
// OMP_WAIT_POLICY=PASSIVE and re-executes the program once. Variables the user set are kept.
// SKYSEP_NO_REEXEC=1 disables it. Returns only when no re-exec happened.
void EnsureFastBlasEnvironment(char** argv);

}  // namespace skysep
