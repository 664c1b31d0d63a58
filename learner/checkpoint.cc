#include "learner/checkpoint.h"

#include <cctype>
#include <charconv>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <google/protobuf/text_format.h>

#include "common/build_info.h"
#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/json.h"
#include "common/config.h"
#include "common/nets/tensor_io.h"
#include "common/tensor_pack.h"
#include "learner/learner_config.h"
#include "learner/legacy_archive.h"
#include "common/nets/precision.h"
#include "common/sim/observation.h"
#include "common/sim/params.h"

namespace skysep::learner {
namespace {

constexpr const char* kMagic = "SKYSEPCK";
// 1: networks as a TorchScript archive (can run code when loaded; only `checkpoint upgrade`
// reads it, as data). 2: networks as a tensor table (common/tensor_pack.h).
constexpr uint32_t kFormat = 2;
constexpr uint32_t kTorchScriptFormat = 1;
// metadata.json is about 1 KB; a larger one is not one skysep wrote.
constexpr size_t kMaxMetadataBytes = 64 * 1024;

template <class T>
std::string Bytes(const T& v) {
  return std::string(reinterpret_cast<const char*>(&v), sizeof(T));
}

// The format number of a checkpoint file's bytes; 0 when they are not one.
uint32_t CheckpointFormat(std::string_view bytes) {
  const size_t m = std::strlen(kMagic);
  if (bytes.size() < m + 4 || bytes.compare(0, m, kMagic) != 0) return 0;
  uint32_t v;
  std::memcpy(&v, bytes.data() + m, 4);
  return v;
}

Sections ReadSections(const std::string& path) {
  const std::string bytes = ReadFile(path);
  if (CheckpointFormat(bytes) == kTorchScriptFormat) {
    throw Error(ErrorCode::kCorrupt,
                "'" + path +
                    "' is a format-1 checkpoint: its networks are a TorchScript archive, which "
                    "can run code when it is loaded, so this build does not load it. Convert it "
                    "once with `skysep checkpoint upgrade " +
                    path + "` (it reads the archive as data and refuses one that holds code)");
  }
  Sections s = UnpackSections(bytes, kMagic, kFormat, path);
  for (const char* key : {"config", "normstats", "counters", "spec", "tensors", "env_rng",
                          "sample_rng", "torch_rng"}) {
    if (!s.count(key)) {
      throw Error(ErrorCode::kCorrupt, "'" + path + "': no '" + key + "' section");
    }
  }
  return s;
}

void CheckSpec(const Sections& s, const nets::NetSpec& spec, const std::string& path) {
  if (s.at("spec") != nets::DescribeSpec(spec)) {
    throw Error(ErrorCode::kInvalidArgument, "checkpoint '" + path + "' holds networks " +
                                                 s.at("spec") + ", this run needs " +
                                                 nets::DescribeSpec(spec));
  }
}

// The actor's tensors as both checkpoint files name them ("actor.<parameter>").
std::vector<nets::NamedTensor> ActorTensors(const nets::Actor& actor) {
  std::vector<nets::NamedTensor> t;
  nets::AppendModuleTensors(*actor, "actor", &t);
  return t;
}

std::string Lower(std::string v) {
  for (char& c : v) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return v;
}

}  // namespace

std::string CheckpointMetadataJson(const CheckpointMeta& meta, const Sac& sac,
                                   const std::string& checkpoint_name,
                                   const std::string& config_text) {
  uint64_t hash = 1469598103934665603ULL;  // FNV-1a, 64 bits
  for (const unsigned char c : config_text) hash = (hash ^ c) * 1099511628211ULL;
  const std::time_t now = std::time(nullptr);
  char utc[32];
  std::strftime(utc, sizeof(utc), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  const pb::Config& c = meta.config;
  const sim::EnvParams params = sim::ResolveEnvParams(c.env());
  const nets::Bf16Support bf16 = nets::DetectBf16Support();
  std::string j = "{\n";
  const auto field = [&](const char* key, const std::string& value, bool last = false) {
    j += fmt::format("  \"{}\": {}{}\n", key, value, last ? "" : ",");
  };
  field("format", JsonString("skysep checkpoint metadata 1"));
  field("checkpoint", JsonString(checkpoint_name));
  field("written_utc", JsonString(utc));
  field("skysep_version", JsonString(kVersion));
  field("skysep_commit", JsonString(GitCommit()));
  field("architecture", JsonString(nets::ArchitectureName(c.learner().architecture())));
  field("algorithm", JsonString(Lower(pb::Algorithm_Name(c.learner().algorithm()))));
  field("networks", JsonString(Lower(pb::LearnerConfig::Networks_Name(c.learner().networks()))));
  field("net_spec", JsonString(nets::DescribeSpec(sac.spec())));
  field("profile", JsonString(sim::ProfileName(c.env().profile())));
  field("observation",
        JsonString(fmt::format("{} ({} values)",
                               sim::ObsViewName(nets::ViewOf(c.learner().architecture())),
                               sim::ObsWidth(nets::ViewOf(c.learner().architecture()), params))));
  field("aircraft",
        params.mixed_traffic()
            ? JsonString(fmt::format("{} to {}", params.num_aircraft_min, params.num_aircraft))
            : std::to_string(params.num_aircraft));
  field("batch", JsonString(fmt::format("{} {}", c.learner().batch_size(),
                                        Lower(pb::BatchMode_Name(c.learner().batch_mode())))));
  field("precision", JsonString(sac.precision().name()));
  field("precision_reason", JsonString(sac.precision().reason));
  field("cpu", JsonString(CpuModel()));
  field("cpu_bf16_flags", JsonString(bf16.cpu_flags));
  field("seed", std::to_string(c.run().seed()));
  field("episodes", std::to_string(meta.counters.episodes));
  // Counted by the in-process trainer; over DDS the learner does not see env steps.
  field("env_steps",
        meta.counters.env_steps > 0 ? std::to_string(meta.counters.env_steps) : "null");
  field("updates", std::to_string(meta.counters.updates));
  field("config_fnv1a64", JsonString(fmt::format("{:016x}", hash)), /*last=*/true);
  return j + "}\n";
}

namespace {

// The sections every checkpoint has but the model: config, normalisation, counters, spec, RNGs.
Sections MetaSections(const CheckpointMeta& meta, const nets::NetSpec& spec) {
  Sections s;
  google::protobuf::TextFormat::PrintToString(meta.config, &s["config"]);
  google::protobuf::TextFormat::PrintToString(meta.normstats, &s["normstats"]);
  s["counters"] = fmt::format("episodes={}\nenv_steps={}\nupdates={}\n", meta.counters.episodes,
                              meta.counters.env_steps, meta.counters.updates);
  s["spec"] = nets::DescribeSpec(spec);
  std::string rng;
  for (const auto& st : meta.env_rng) rng += Bytes(st);
  s["env_rng"] = rng;
  s["sample_rng"] = Bytes(meta.sample_rng);
  s["torch_rng"] = meta.torch_rng;
  return s;
}

}  // namespace

void SaveCheckpoint(const std::string& path, const CheckpointMeta& meta, const Sac& sac) {
  if (const std::string bad = sac.NonFiniteParameter(); !bad.empty()) {
    throw Error(ErrorCode::kDiverged, "not writing checkpoint '" + path + "': parameter '" + bad +
                                          "' is not finite (an existing checkpoint is kept)");
  }
  Sections s = MetaSections(meta, sac.spec());
  s["tensors"] = sac.SaveToString();
  WriteFileAtomic(path, PackSections(kMagic, kFormat, s));
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const auto beside = [&](const char* name) {
    return (dir.empty() ? std::filesystem::path(".") : dir) / name;
  };
  // The actor alone, for evaluation and the Python package: a tenth of the size.
  Sections a = MetaSections(meta, sac.spec());
  a["tensors"] = nets::PackNamedTensors(ActorTensors(sac.actor()));
  a["actor_only"] = "1";
  WriteFileAtomic(beside(kActorFile).string(), PackSections(kMagic, kFormat, a));
  WriteFileAtomic(beside(kMetadataFile).string(),
                  CheckpointMetadataJson(meta, sac, std::filesystem::path(path).filename().string(),
                                         s["config"]));
}

namespace {

// The string fields of a flat JSON object (metadata.json's own layout: one "key": value a
// line), read in one pass without recursion; other values and malformed lines are skipped.
std::map<std::string, std::string> StringFields(const std::string& json) {
  std::map<std::string, std::string> out;
  size_t i = 0;
  const size_t n = json.size();
  const auto skip_space = [&] {
    while (i < n && (json[i] == ' ' || json[i] == '\t')) ++i;
  };
  while (i < n) {
    const size_t eol = std::min(json.find('\n', i), n);
    skip_space();
    std::string key;
    bool ok = i < eol && json[i] == '"';
    for (++i; ok && i < eol && json[i] != '"'; ++i) {
      const char c = json[i];
      ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
      key += c;
    }
    ok = ok && i < eol && !key.empty();
    ++i;
    skip_space();
    ok = ok && i < eol && json[i] == ':';
    ++i;
    skip_space();
    ok = ok && i < eol && json[i] == '"';
    std::string value;
    for (++i; ok && i < eol && json[i] != '"'; ++i) {
      if (json[i] == '\\' && i + 1 < eol) ++i;  // an escape: the next character as it is
      value += json[i];
    }
    if (ok && i < eol) out[key] = value;
    i = eol + 1;
  }
  return out;
}

// metadata.json beside a checkpoint describes the same networks, or the files are of different
// runs (copied or moved apart): refused naming the field. A metadata.json older than its
// checkpoint (a kill between the two writes) differs at most in counters and time.
void CheckMetadataBeside(const std::string& path, const pb::Config& c) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const std::filesystem::path md = (dir.empty() ? std::filesystem::path(".") : dir) / kMetadataFile;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(md, ec)) return;
  const auto size = std::filesystem::file_size(md, ec);
  if (ec || size > kMaxMetadataBytes) {
    throw Error(ErrorCode::kCorrupt,
                fmt::format("'{}' is {} bytes, over the {} a checkpoint's metadata has: it is "
                            "not one skysep wrote (remove it to use the checkpoint)",
                            md.string(), size, kMaxMetadataBytes));
  }
  const auto fields = StringFields(ReadFile(md.string()));
  const std::pair<const char*, std::string> expected[] = {
      {"architecture", nets::ArchitectureName(c.learner().architecture())},
      {"algorithm", Lower(pb::Algorithm_Name(c.learner().algorithm()))},
      {"networks", Lower(pb::LearnerConfig::Networks_Name(c.learner().networks()))},
      {"profile", sim::ProfileName(c.env().profile())},
  };
  for (const auto& [key, want] : expected) {
    const auto it = fields.find(key);
    if (it == fields.end()) continue;  // an older metadata.json may lack a field
    if (it->second != want) {
      throw Error(ErrorCode::kCorrupt,
                  fmt::format("'{}' says {} = {}, but '{}' holds {} = {}: the two files are of "
                              "different runs (put each checkpoint with its own metadata.json, "
                              "or remove the stray one)",
                              md.string(), key, it->second, path, key, want));
    }
  }
}

}  // namespace

namespace {

// The meta sections (config, normstats, counters, RNGs) of a checkpoint's sections.
CheckpointMeta ParseMeta(const Sections& s, const std::string& path) {
  CheckpointMeta m;
  if (!google::protobuf::TextFormat::ParseFromString(s.at("config"), &m.config) ||
      !google::protobuf::TextFormat::ParseFromString(s.at("normstats"), &m.normstats)) {
    throw Error(ErrorCode::kCorrupt, "'" + path + "': config or normstats section does not parse");
  }
  std::istringstream counters(s.at("counters"));
  std::string line;
  while (std::getline(counters, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    int64_t v = 0;
    const char* first = line.data() + eq + 1;
    const char* last = line.data() + line.size();
    const auto [end, err] = std::from_chars(first, last, v);
    if (err != std::errc() || end != last || v < 0) {
      throw Error(ErrorCode::kCorrupt,
                  "'" + path + "': counter line '" + line.substr(0, 64) + "' is not a count");
    }
    const std::string k = line.substr(0, eq);
    if (k == "episodes") m.counters.episodes = v;
    if (k == "env_steps") m.counters.env_steps = v;
    if (k == "updates") m.counters.updates = v;
  }
  const std::string& rng = s.at("env_rng");
  if (rng.size() % sizeof(sim::Rng::State) != 0 ||
      s.at("sample_rng").size() != sizeof(sim::Rng::State)) {
    throw Error(ErrorCode::kCorrupt, "'" + path + "': RNG sections have the wrong size");
  }
  m.env_rng.resize(rng.size() / sizeof(sim::Rng::State));
  std::memcpy(m.env_rng.data(), rng.data(), rng.size());
  std::memcpy(&m.sample_rng, s.at("sample_rng").data(), sizeof(sim::Rng::State));
  m.torch_rng = s.at("torch_rng");
  // The networks are built from this config: it is held to the limits of any other.
  ConfigErrors errors;
  RequireFiniteNumbers(m.config, &errors);
  sim::ValidateEnvConfig(m.config.env(), &errors);
  ValidateLearnerConfig(m.config.learner(), &errors);
  if (!errors.empty()) {
    throw Error(ErrorCode::kCorrupt, fmt::format("'{}': its config is not valid: {}", path,
                                                 fmt::join(errors.errors(), "; ")));
  }
  CheckMetadataBeside(path, m.config);
  return m;
}

// The networks a checkpoint's config and normalisation describe.
nets::NetSpec SpecOf(const CheckpointMeta& m, const std::string& path) {
  const sim::EnvParams params = sim::ResolveEnvParams(m.config.env());
  const sim::Normalizer normalizer(m.normstats, params, path);
  return nets::Featurizer(m.config.learner().architecture(), params, normalizer)
      .Spec(m.config.learner());
}

// The format-1 archive's value of each tensor of `want`, under the archive's own names: the
// networks', log_alpha and updates as they are; "<opt>.step" and "<opt>.<i>.exp_avg(_sq)" from
// the optimiser's state of its i-th parameter (the archive keys states by a pointer string,
// listed in order in its param_groups); a state not there yet is step 0 and zeros.
std::string UpgradedTensors(const std::map<std::string, LegacyValue>& old,
                            const std::vector<TensorSpec>& want, const std::string& path) {
  std::vector<std::string> made;  // bytes the entries below view
  made.reserve(want.size());
  std::vector<TensorEntry> out;
  const auto fail = [&](const std::string& name, const std::string& why) {
    throw Error(ErrorCode::kCorrupt,
                fmt::format("'{}': cannot upgrade tensor '{}': {}", path, name, why));
  };
  const auto get = [&](const std::string& key) -> const LegacyValue* {
    const auto it = old.find(key);
    return it == old.end() ? nullptr : &it->second;
  };
  const auto state_key = [&](const std::string& opt, int64_t i) {
    const LegacyValue* k = get(fmt::format("{}.param_groups.param_groups/0.params/{}", opt, i));
    if (!k || k->kind != LegacyValue::Kind::kString) fail(opt, fmt::format("no parameter {}", i));
    return opt + ".state." + k->s;
  };
  for (const TensorSpec& w : want) {
    const size_t dot = w.name.find('.');
    const std::string head = w.name.substr(0, dot);
    const std::string rest = dot == std::string::npos ? "" : w.name.substr(dot + 1);
    const bool opt = head.size() > 4 && head.compare(head.size() - 4, 4, "_opt") == 0;
    if (opt && rest == "step") {
      std::string bytes;
      for (int64_t i = 0; i < w.shape.at(0); ++i) {
        const LegacyValue* st = get(state_key(head, i) + ".step");
        const int64_t step = st && st->kind == LegacyValue::Kind::kInt ? st->i : 0;
        bytes.append(reinterpret_cast<const char*>(&step), 8);
      }
      made.push_back(std::move(bytes));
      out.push_back({w, made.back()});
      continue;
    }
    const LegacyValue* v = nullptr;
    if (opt) {
      const size_t d2 = rest.find('.');
      v = get(state_key(head, std::stoll(rest.substr(0, d2))) + "." + rest.substr(d2 + 1));
      if (!v) {  // no state yet: Adam's own start
        made.emplace_back(static_cast<size_t>(Numel(w.shape)) * DTypeSize(w.dtype), '\0');
        out.push_back({w, made.back()});
        continue;
      }
    } else {
      v = get(w.name);
    }
    if (!v || v->kind != LegacyValue::Kind::kTensor) fail(w.name, "not in the archive");
    if (v->tensor.spec.dtype != w.dtype || v->tensor.spec.shape != w.shape) {
      fail(w.name, "the archive's is " + DescribeTensor(v->tensor.spec) + ", the network's " +
                       DescribeTensor(w));
    }
    out.push_back({w, v->tensor.bytes});
  }
  return PackTensors(out);
}

}  // namespace

CheckpointMeta ReadCheckpointMeta(const std::string& path) {
  return ParseMeta(ReadSections(path), path);
}

std::string UpgradeCheckpoint(const std::string& path, bool keep_backup) {
  const std::string bytes = ReadFile(path);
  const uint32_t format = CheckpointFormat(bytes);
  if (format == kFormat) return "'" + path + "' is format 2 already: left as it is";
  if (format != kTorchScriptFormat) {
    throw Error(ErrorCode::kCorrupt, "'" + path + "' is not a skysep checkpoint of format 1");
  }
  Sections s = UnpackSections(bytes, kMagic, kTorchScriptFormat, path);
  for (const char* key :
       {"config", "normstats", "counters", "spec", "model", "env_rng", "sample_rng", "torch_rng"}) {
    if (!s.count(key)) throw Error(ErrorCode::kCorrupt, "'" + path + "': no '" + key + "' section");
  }
  const CheckpointMeta meta = ParseMeta(s, path);
  const nets::NetSpec spec = SpecOf(meta, path);
  CheckSpec(s, spec, path);
  const auto old = ReadLegacyArchive(s.at("model"), path);
  // Checked by the loader itself: every name, shape and finite value.
  if (s.count("actor_only")) {
    nets::Actor actor(spec);
    const auto tensors = ActorTensors(actor);
    s["tensors"] = UpgradedTensors(old, nets::SpecsOf(tensors), path);
    nets::LoadNamedTensors(s.at("tensors"), tensors, path);
  } else {
    Sac sac(meta.config.learner(), spec, nets::PrecisionChoice{false, "checkpoint upgrade"});
    s["tensors"] = UpgradedTensors(old, sac.StateSpecs(), path);
    sac.LoadFromString(s.at("tensors"), path);
  }
  s.erase("model");
  if (keep_backup) {
    const std::string backup = path + ".format1";
    std::error_code ec;
    if (!std::filesystem::copy_file(path, backup, ec)) {
      throw Error(ErrorCode::kIo, "cannot keep '" + backup + "' (" +
                                      (ec ? ec.message() : std::string("it exists")) +
                                      "): nothing upgraded");
    }
  }
  WriteFileAtomic(path, PackSections(kMagic, kFormat, s));
  return fmt::format("'{}': upgraded to format 2 ({}){}", path,
                     s.count("actor_only") ? "actor" : "full checkpoint",
                     keep_backup ? ", the format-1 file kept as '" + path + ".format1'" : "");
}

void LoadCheckpointModel(const std::string& path, Sac* sac) {
  const Sections s = ReadSections(path);
  if (s.count("actor_only")) {
    throw Error(ErrorCode::kInvalidArgument,
                "'" + path +
                    "' holds the actor alone (for eval and the Python package): a run "
                    "resumes from its full " +
                    std::string(kCheckpointFile));
  }
  CheckSpec(s, sac->spec(), path);
  sac->LoadFromString(s.at("tensors"), path);
}

void LoadCheckpointActor(const std::string& path, nets::Actor* actor) {
  const Sections s = ReadSections(path);
  CheckSpec(s, (*actor)->spec(), path);
  const std::vector<nets::NamedTensor> want = ActorTensors(*actor);
  if (s.count("actor_only")) {
    nets::LoadNamedTensors(s.at("tensors"), want, path);
    return;
  }
  // A full checkpoint: its actor's tensors, the others left unread.
  std::vector<TensorEntry> mine;
  for (const TensorEntry& e : ListTensors(s.at("tensors"), path)) {
    if (e.spec.name.rfind("actor.", 0) == 0) mine.push_back(e);
  }
  nets::LoadNamedTensors(PackTensors(mine), want, path);
}

LoadedActor LoadActorFor(const std::string& path, const sim::EnvParams& params,
                         int64_t attention_k) {
  LoadedActor a;
  a.meta = ReadCheckpointMeta(path);
  if (attention_k >= 0)
    a.meta.config.mutable_learner()->set_attention_k(static_cast<int32_t>(attention_k));
  a.normalizer = std::make_unique<sim::Normalizer>(a.meta.normstats, params, path);
  const pb::LearnerConfig& l = a.meta.config.learner();
  a.featurizer = std::make_unique<nets::Featurizer>(l.architecture(), params, *a.normalizer);
  a.featurizer->set_nearest_keys(l.attention_k());
  a.actor = nets::Actor(a.featurizer->Spec(l));
  LoadCheckpointActor(path, &a.actor);
  return a;
}

}  // namespace skysep::learner
