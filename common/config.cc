#include "common/config.h"

#include <algorithm>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>

#include "common/checkpoint_file.h"
#include "common/error.h"

namespace skysep {
namespace gp = google::protobuf;

void ConfigErrors::ThrowIfAny() const {
  if (errors_.empty()) return;
  std::string msg = "invalid configuration:";
  for (const auto& e : errors_) msg += "\n  " + e;
  throw Error(ErrorCode::kInvalidArgument, msg);
}

void MaterializeDefaults(gp::Message* msg) {
  const gp::Descriptor* d = msg->GetDescriptor();
  const gp::Reflection* r = msg->GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const gp::FieldDescriptor* f = d->field(i);
    if (f->is_repeated()) continue;
    // A scalar without an explicit default has a context-dependent one (e.g. the profile's).
    if (f->cpp_type() != gp::FieldDescriptor::CPPTYPE_MESSAGE && !f->has_default_value()) continue;
    switch (f->cpp_type()) {
      case gp::FieldDescriptor::CPPTYPE_MESSAGE:
        MaterializeDefaults(r->MutableMessage(msg, f));
        break;
      case gp::FieldDescriptor::CPPTYPE_INT32:
        r->SetInt32(msg, f, r->GetInt32(*msg, f));
        break;
      case gp::FieldDescriptor::CPPTYPE_INT64:
        r->SetInt64(msg, f, r->GetInt64(*msg, f));
        break;
      case gp::FieldDescriptor::CPPTYPE_UINT32:
        r->SetUInt32(msg, f, r->GetUInt32(*msg, f));
        break;
      case gp::FieldDescriptor::CPPTYPE_UINT64:
        r->SetUInt64(msg, f, r->GetUInt64(*msg, f));
        break;
      case gp::FieldDescriptor::CPPTYPE_DOUBLE:
        r->SetDouble(msg, f, r->GetDouble(*msg, f));
        break;
      case gp::FieldDescriptor::CPPTYPE_FLOAT:
        r->SetFloat(msg, f, r->GetFloat(*msg, f));
        break;
      case gp::FieldDescriptor::CPPTYPE_BOOL:
        r->SetBool(msg, f, r->GetBool(*msg, f));
        break;
      case gp::FieldDescriptor::CPPTYPE_ENUM:
        r->SetEnum(msg, f, r->GetEnum(*msg, f));
        break;
      case gp::FieldDescriptor::CPPTYPE_STRING:
        r->SetString(msg, f, r->GetString(*msg, f));
        break;
    }
  }
}

pb::Config DefaultConfig() {
  pb::Config c;
  MaterializeDefaults(&c);
  return c;
}

namespace {

class CollectErrors : public gp::io::ErrorCollector {
 public:
  explicit CollectErrors(std::string source) : source_(std::move(source)) {}
  void AddError(int line, gp::io::ColumnNumber column, const std::string& message) override {
    if (!text_.empty()) text_ += "\n";
    text_ += fmt::format("{}:{}:{}: {}", source_, line + 1, column + 1, message);
  }
  void AddWarning(int line, gp::io::ColumnNumber column, const std::string& message) override {
    AddError(line, column, "warning: " + message);
  }
  const std::string& text() const { return text_; }

 private:
  std::string source_;
  std::string text_;
};

std::string FieldList(const gp::Descriptor* d) {
  std::string out;
  for (int i = 0; i < d->field_count(); ++i) {
    if (i) out += ", ";
    out += d->field(i)->name();
  }
  return out;
}

template <class T>
bool ParseInt(const std::string& s, T* out) {
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, *out);
  return ec == std::errc() && ptr == end;
}

bool ParseDouble(const std::string& s, double* out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(*out);
}

bool EqualsIgnoreCase(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  }
  return true;
}

}  // namespace

pb::Config ParseConfigText(const std::string& text, const std::string& source_name,
                           bool with_defaults) {
  pb::Config config;
  CollectErrors errors(source_name);
  gp::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text, &config)) {
    throw Error(ErrorCode::kParse,
                errors.text().empty() ? source_name + ": cannot parse" : errors.text());
  }
  if (with_defaults) MaterializeDefaults(&config);
  return config;
}

pb::Config LoadConfigFile(const std::string& path, bool with_defaults) {
  // A config is a few KB; a MB is far more than any.
  return ParseConfigText(ReadBoundedFile(path, "config file '" + path + "'", 1 << 20), path,
                         with_defaults);
}

namespace {

// Sets scalar field `f` of `msg` (at `walked` in the config) from its text; `fail` throws with why
// it cannot.
void SetFromText(gp::Message* msg, const gp::FieldDescriptor* f, const std::string& walked,
                 const std::string& value, const std::function<void(const std::string&)>& fail) {
  const gp::Reflection* r = msg->GetReflection();
  switch (f->cpp_type()) {
    case gp::FieldDescriptor::CPPTYPE_MESSAGE:
      fail("'" + walked + "' is a section (fields: " + FieldList(f->message_type()) +
           "); set one of its fields");
      break;
    case gp::FieldDescriptor::CPPTYPE_INT32: {
      int32_t v = 0;
      if (!ParseInt(value, &v)) fail("'" + value + "' is not a 32-bit integer");
      r->SetInt32(msg, f, v);
      break;
    }
    case gp::FieldDescriptor::CPPTYPE_INT64: {
      int64_t v = 0;
      if (!ParseInt(value, &v)) fail("'" + value + "' is not a 64-bit integer");
      r->SetInt64(msg, f, v);
      break;
    }
    case gp::FieldDescriptor::CPPTYPE_UINT32: {
      uint32_t v = 0;
      if (!ParseInt(value, &v)) fail("'" + value + "' is not an unsigned 32-bit integer");
      r->SetUInt32(msg, f, v);
      break;
    }
    case gp::FieldDescriptor::CPPTYPE_UINT64: {
      uint64_t v = 0;
      if (!ParseInt(value, &v)) fail("'" + value + "' is not an unsigned 64-bit integer");
      r->SetUInt64(msg, f, v);
      break;
    }
    case gp::FieldDescriptor::CPPTYPE_DOUBLE:
    case gp::FieldDescriptor::CPPTYPE_FLOAT: {
      double v = 0;
      if (!ParseDouble(value, &v)) fail("'" + value + "' is not a finite number");
      if (f->cpp_type() == gp::FieldDescriptor::CPPTYPE_FLOAT) {
        r->SetFloat(msg, f, static_cast<float>(v));
      } else {
        r->SetDouble(msg, f, v);
      }
      break;
    }
    case gp::FieldDescriptor::CPPTYPE_BOOL: {
      if (value == "true" || value == "1") {
        r->SetBool(msg, f, true);
      } else if (value == "false" || value == "0") {
        r->SetBool(msg, f, false);
      } else {
        fail("'" + value + "' is not a boolean (true or false)");
      }
      break;
    }
    case gp::FieldDescriptor::CPPTYPE_ENUM: {
      const gp::EnumDescriptor* e = f->enum_type();
      const gp::EnumValueDescriptor* found = nullptr;
      std::string names;
      for (int i = 0; i < e->value_count(); ++i) {
        const std::string& n = e->value(i)->name();
        names += (i ? ", " : "") + n;
        std::string dashed = n;
        for (char& c : dashed) c = c == '_' ? '-' : c;
        if (EqualsIgnoreCase(n, value) || EqualsIgnoreCase(dashed, value)) found = e->value(i);
      }
      if (found == nullptr) fail("'" + value + "' is not one of " + names);
      r->SetEnum(msg, f, found);
      break;
    }
    case gp::FieldDescriptor::CPPTYPE_STRING:
      r->SetString(msg, f, value);
      break;
  }
}

}  // namespace

void ApplyOverride(gp::Message* config, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw Error(ErrorCode::kInvalidArgument,
                "--set '" + assignment + "': expected section.field=value");
  }
  const std::string path = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  const auto fail = [&](const std::string& why) {
    throw Error(ErrorCode::kInvalidArgument, "--set " + assignment + ": " + why);
  };

  gp::Message* msg = config;
  std::string walked;
  size_t start = 0;
  while (true) {
    const size_t dot = path.find('.', start);
    const std::string name = path.substr(start, dot == std::string::npos ? dot : dot - start);
    const gp::Descriptor* d = msg->GetDescriptor();
    const gp::FieldDescriptor* f = d->FindFieldByName(name);
    const std::string where = walked.empty() ? "the config" : "'" + walked + "'";
    if (f == nullptr) {
      fail(where + " has no field '" + name + "' (fields: " + FieldList(d) + ")");
    }
    walked += (walked.empty() ? "" : ".") + name;
    if (f->is_repeated()) fail("'" + walked + "' is a list; set it in a config file");
    const gp::Reflection* r = msg->GetReflection();
    if (dot != std::string::npos) {
      if (f->cpp_type() != gp::FieldDescriptor::CPPTYPE_MESSAGE) {
        fail("'" + walked + "' is a value, not a section");
      }
      msg = r->MutableMessage(msg, f);
      start = dot + 1;
      continue;
    }
    SetFromText(msg, f, walked, value, fail);
    return;
  }
}

std::string ConfigToText(const pb::Config& config) {
  pb::Config full = config;
  MaterializeDefaults(&full);
  gp::TextFormat::Printer printer;
  std::string out;
  printer.PrintToString(full, &out);
  return out;
}

void SaveConfig(const pb::Config& config, const std::string& path) {
  // Atomically: the run's processes read this file as their --config while the learner writes
  // it again; a truncated file would parse as the defaults (another domain, another run).
  const std::string header =
      "# The effective configuration of this run (skysep, protobuf text format).\n";
  WriteFileAtomic(path, header + ConfigToText(config));
}

namespace {
void RequireFiniteIn(const gp::Message& msg, const std::string& prefix, ConfigErrors* errors) {
  const gp::Reflection* r = msg.GetReflection();
  std::vector<const gp::FieldDescriptor*> fields;
  r->ListFields(msg, &fields);
  for (const gp::FieldDescriptor* f : fields) {
    const std::string name = prefix + f->name();
    const int n = f->is_repeated() ? r->FieldSize(msg, f) : 1;
    for (int i = 0; i < n; ++i) {
      const std::string at = f->is_repeated() ? fmt::format("{}[{}]", name, i) : name;
      switch (f->cpp_type()) {
        case gp::FieldDescriptor::CPPTYPE_MESSAGE:
          RequireFiniteIn(
              f->is_repeated() ? r->GetRepeatedMessage(msg, f, i) : r->GetMessage(msg, f), at + ".",
              errors);
          break;
        case gp::FieldDescriptor::CPPTYPE_DOUBLE: {
          const double v =
              f->is_repeated() ? r->GetRepeatedDouble(msg, f, i) : r->GetDouble(msg, f);
          errors->Require(std::isfinite(v), at, v, "must be a finite number");
          break;
        }
        case gp::FieldDescriptor::CPPTYPE_FLOAT: {
          const float v = f->is_repeated() ? r->GetRepeatedFloat(msg, f, i) : r->GetFloat(msg, f);
          errors->Require(std::isfinite(v), at, v, "must be a finite number");
          break;
        }
        default:
          break;
      }
    }
  }
}
}  // namespace

void RequireFiniteNumbers(const gp::Message& config, ConfigErrors* errors) {
  RequireFiniteIn(config, "", errors);
}

bool ValidRunId(std::string_view id) {
  if (id.empty() || id.size() > 64) return false;
  return std::all_of(id.begin(), id.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_';
  });
}

void ValidateRunConfig(const pb::RunConfig& c, ConfigErrors* errors) {
  errors->Require(ValidRunId(c.run_id()), "run.run_id", "'" + c.run_id() + "'",
                  std::string("must be ") + kRunIdRule);
  errors->Require(!c.out_dir().empty(), "run.out_dir", "''", "must not be empty");
  errors->Require(c.episodes() >= 1, "run.episodes", c.episodes(), "must be >= 1");
  errors->Require(c.tensorboard_every_updates() >= 1 && c.tensorboard_every_updates() <= 1000000,
                  "run.tensorboard_every_updates", c.tensorboard_every_updates(),
                  "must be in [1, 1000000]");
  errors->Require(c.keep_actor_every_episodes() >= 0 && c.keep_actor_every_episodes() <= 1000000000,
                  "run.keep_actor_every_episodes", c.keep_actor_every_episodes(),
                  "must be in [0, 1000000000] (0 = keep only the latest actor)");
}

void ValidateRuntimeConfig(const pb::RuntimeConfig& c, ConfigErrors* errors) {
  errors->Require(c.torch_threads() >= 0 && c.torch_threads() <= 256, "runtime.torch_threads",
                  c.torch_threads(), "must be in [0, 256] (0 = one per core)");
}

void ValidateTransportConfig(const pb::TransportConfig& c, ConfigErrors* errors) {
  // Cyclone's default port mapping (7400 + 250 * domain) leaves room for domains 0..230.
  errors->Require(c.domain_id() >= -1 && c.domain_id() <= 230, "transport.domain_id", c.domain_id(),
                  "must be in [0, 230], or -1 (auto)");
}

int DomainId(const pb::TransportConfig& t, std::string_view run_id) {
  if (t.domain_id() >= 0) return t.domain_id();
  if (t.security() == pb::OFF || !t.security_dir().empty()) return 0;
  return 1 + static_cast<int>(Fnv1a64(run_id.data(), run_id.size()) % 99);
}

}  // namespace skysep
