// One spdlog wrapper. Library code gets a named logger per component and never prints; only a
// program's main calls SetupLogging.
#pragma once

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace skysep::log {

// The logger of one component ("actor", "replay", "learner", "sim", "dds", "config", ...),
// created on first use with the sinks and level SetupLogging set. Thread-safe.
std::shared_ptr<spdlog::logger> Get(const std::string& component);

// Parses "trace|debug|info|warn|error|off"; throws Error(kInvalidArgument) otherwise.
spdlog::level::level_enum ParseLevel(const std::string& name);

// Sends every logger to stderr (and to `file` when not empty) at `level`. Call once from main.
void SetupLogging(spdlog::level::level_enum level, const std::string& file = "");

}  // namespace skysep::log
