// What this binary is and the machine it runs on, for the records a run leaves (metadata.json).
#pragma once

#include <string>

namespace skysep {

inline constexpr const char* kVersion = "0.1.0";

// The git commit the binary was built from ("<40 hex>", "<40 hex>-dirty" with uncommitted
// changes to tracked files, "unknown" outside a git checkout); refreshed at every build.
const char* GitCommit();

// /proc/cpuinfo's model name, "unknown" when it has none.
std::string CpuModel();

}  // namespace skysep
