// Loading, overriding, validating and saving the system configuration (proto/config.proto).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "proto/config.pb.h"

namespace google::protobuf {
class Message;
}

namespace skysep {

// Collects every violated rule of a config so that one start-up error names all of them, each
// as "<field> = <value>: <rule>".
class ConfigErrors {
 public:
  template <class T>
  void Require(bool ok, std::string_view field, const T& value, std::string_view rule) {
    if (!ok) errors_.push_back(fmt::format("{} = {}: {}", field, value, rule));
  }
  void Add(std::string message) { errors_.push_back(std::move(message)); }
  bool empty() const { return errors_.empty(); }
  const std::vector<std::string>& errors() const { return errors_; }
  // Throws Error(kInvalidArgument) listing every violation; returns when there is none.
  void ThrowIfAny() const;

 private:
  std::vector<std::string> errors_;
};

// Every field at its default value, all of them present (so printing shows each one).
pb::Config DefaultConfig();

// Sets every unset field of `msg` (recursively) that has an explicit default to that default,
// so it is printed. Fields without one (defaults that depend on other fields) stay unset.
void MaterializeDefaults(google::protobuf::Message* msg);

// Parses protobuf text format on top of the defaults. Throws Error(kNotFound) for a missing
// file and Error(kParse) naming file, line and column for unknown fields or type errors.
// With `with_defaults` false, only the fields the file sets are present.
pb::Config LoadConfigFile(const std::string& path, bool with_defaults = true);
pb::Config ParseConfigText(const std::string& text, const std::string& source_name,
                           bool with_defaults = true);

// Applies one `section.field=value` override, type-checked against the schema. Throws
// Error(kInvalidArgument) naming the assignment and what is wrong with it.
void ApplyOverride(google::protobuf::Message* config, const std::string& assignment);

// Protobuf text format of the config, every field shown.
std::string ConfigToText(const pb::Config& config);

// Writes ConfigToText to `path` atomically (a reader sees the old file or the new one, never
// part of one); throws Error(kIo) on failure.
void SaveConfig(const pb::Config& config, const std::string& path);

// Every float and double field that is set, in every section and list, must be finite (a
// config file can write nan and inf; --set refuses them already).
void RequireFiniteNumbers(const google::protobuf::Message& config, ConfigErrors* errors);

// Rules of the sections common/ owns.
// A run id (run.run_id; a DDS partition, a directory name, an argument of `monitor --run`):
// 1-64 characters of letters, digits, '-' and '_'.
inline constexpr const char* kRunIdRule = "1-64 characters of letters, digits, '-' and '_'";
bool ValidRunId(std::string_view id);
void ValidateRunConfig(const pb::RunConfig& c, ConfigErrors* errors);
void ValidateRuntimeConfig(const pb::RuntimeConfig& c, ConfigErrors* errors);
void ValidateTransportConfig(const pb::TransportConfig& c, ConfigErrors* errors);
// The DDS domain of run `run_id`: transport.domain_id unless it is -1 (auto); then, for a run
// with its own CA (security on, no security_dir), 1 + FNV-1a(run_id) % 99 (1..99; tests use 100
// and up), else 0. Every
// process of a run, and a monitor given its id, computes the same.
int DomainId(const pb::TransportConfig& t, std::string_view run_id);

}  // namespace skysep
