#include "common/blas_env.h"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace skysep {

std::string BlasCoreName() {
  using CoreNameFn = char* (*)();
  auto fn = reinterpret_cast<CoreNameFn>(dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  if (fn == nullptr) return "";
  const char* name = fn();
  return name ? std::string(name) : std::string();
}

namespace {
bool IsWeakerThanAvx2(const std::string& core) {
  static const char* kOld[] = {"Prescott",  "Core2",  "Penryn",     "Dunnington",
                               "Nehalem",   "Atom",   "Katmai",     "Coppermine",
                               "Northwood", "Banias", "Sandybridge"};
  for (const char* k : kOld) {
    if (strcasecmp(core.c_str(), k) == 0) return true;
  }
  return false;
}
}  // namespace

BlasEnvPlan PlanBlasEnvironment(const std::string& core, const char* user_coretype,
                                const char* user_wait_policy, bool cpu_avx512, bool cpu_avx2) {
  BlasEnvPlan plan;
  if (user_coretype == nullptr && !core.empty()) {
    const bool weak = IsWeakerThanAvx2(core);
    if (cpu_avx512 && (weak || strcasecmp(core.c_str(), "Haswell") == 0 ||
                       strcasecmp(core.c_str(), "Zen") == 0)) {
      plan.coretype = "SkylakeX";
    } else if (cpu_avx2 && weak) {
      plan.coretype = "Haswell";
    }
  }
  if (user_wait_policy == nullptr) plan.wait_policy = "PASSIVE";
  return plan;
}

void EnsureFastBlasEnvironment(char** argv) {
  if (const char* no = std::getenv("SKYSEP_NO_REEXEC"); no && std::strcmp(no, "1") == 0) return;
  if (std::getenv("SKYSEP_BLAS_REEXECED") != nullptr) return;
  __builtin_cpu_init();
  const BlasEnvPlan plan = PlanBlasEnvironment(
      BlasCoreName(), std::getenv("OPENBLAS_CORETYPE"), std::getenv("OMP_WAIT_POLICY"),
      __builtin_cpu_supports("avx512f"), __builtin_cpu_supports("avx2"));
  if (plan.empty()) return;
  if (!plan.coretype.empty()) setenv("OPENBLAS_CORETYPE", plan.coretype.c_str(), 1);
  if (!plan.wait_policy.empty()) setenv("OMP_WAIT_POLICY", plan.wait_policy.c_str(), 1);
  setenv("SKYSEP_BLAS_REEXECED", "1", 1);
  execv("/proc/self/exe", argv);
  // exec failed: carry on with the slow settings rather than not at all.
  std::fprintf(stderr, "skysep: warning: could not re-execute with fast BLAS settings: %s\n",
               std::strerror(errno));
}

}  // namespace skysep
