#include "common/log.h"

#include <mutex>
#include <vector>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include "common/error.h"

namespace skysep::log {
namespace {

struct State {
  std::mutex mu;
  std::vector<spdlog::sink_ptr> sinks;
  spdlog::level::level_enum level = spdlog::level::info;
};

constexpr const char* kPattern = "%Y-%m-%d %H:%M:%S.%e %^%-5l%$ [%n] %v";

State& GetState() {
  static State* state = new State();
  return *state;
}

}  // namespace

std::shared_ptr<spdlog::logger> Get(const std::string& component) {
  State& s = GetState();
  std::lock_guard<std::mutex> lock(s.mu);
  if (auto existing = spdlog::get(component)) return existing;
  if (s.sinks.empty()) s.sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  auto logger = std::make_shared<spdlog::logger>(component, s.sinks.begin(), s.sinks.end());
  logger->set_level(s.level);
  logger->set_pattern(kPattern);
  spdlog::register_logger(logger);
  return logger;
}

spdlog::level::level_enum ParseLevel(const std::string& name) {
  static const char* kNames[] = {"trace", "debug", "info", "warn", "error", "critical", "off"};
  for (int i = 0; i < 7; ++i) {
    if (name == kNames[i]) return static_cast<spdlog::level::level_enum>(i);
  }
  throw Error(ErrorCode::kInvalidArgument,
              "--log-level = '" + name + "': must be one of trace, debug, info, warn, error, off");
}

void SetupLogging(spdlog::level::level_enum level, const std::string& file) {
  State& s = GetState();
  std::lock_guard<std::mutex> lock(s.mu);
  s.level = level;
  s.sinks.clear();
  s.sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (!file.empty()) s.sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(file));
  // Existing loggers get the new sinks, and the pattern again (it lives in the sinks).
  spdlog::apply_all([&](std::shared_ptr<spdlog::logger> l) {
    l->sinks() = s.sinks;
    l->set_level(level);
    l->set_pattern(kPattern);
  });
}

}  // namespace skysep::log
