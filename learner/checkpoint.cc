#include "learner/checkpoint.h"

#include <cctype>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <fmt/format.h>
#include <google/protobuf/text_format.h>

#include "common/build_info.h"
#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/json.h"
#include "common/nets/precision.h"
#include "common/sim/observation.h"
#include "common/sim/params.h"

namespace skysep::learner {
namespace {

constexpr const char* kMagic = "SKYSEPCK";
constexpr uint32_t kFormat = 1;

template <class T>
std::string Bytes(const T& v) {
  return std::string(reinterpret_cast<const char*>(&v), sizeof(T));
}

Sections ReadSections(const std::string& path) {
  Sections s = UnpackSections(ReadFile(path), kMagic, kFormat, path);
  for (const char* key :
       {"config", "normstats", "counters", "spec", "model", "env_rng", "sample_rng", "torch_rng"}) {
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
  {
    std::ostringstream os;
    torch::serialize::OutputArchive archive;
    sac.Save(&archive);
    archive.save_to(os);
    s["model"] = os.str();
  }
  WriteFileAtomic(path, PackSections(kMagic, kFormat, s));
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const auto beside = [&](const char* name) {
    return (dir.empty() ? std::filesystem::path(".") : dir) / name;
  };
  // The actor alone, for evaluation and the Python package: a tenth of the size.
  Sections a = MetaSections(meta, sac.spec());
  {
    std::ostringstream os;
    torch::serialize::OutputArchive archive, sub;
    sac.actor()->save(sub);
    archive.write("actor", sub);
    archive.save_to(os);
    a["model"] = os.str();
  }
  a["actor_only"] = "1";
  WriteFileAtomic(beside(kActorFile).string(), PackSections(kMagic, kFormat, a));
  WriteFileAtomic(beside(kMetadataFile).string(),
                  CheckpointMetadataJson(meta, sac, std::filesystem::path(path).filename().string(),
                                         s["config"]));
}

namespace {

// The string fields of a flat JSON object (metadata.json's own layout: one "key": value a line).
std::map<std::string, std::string> StringFields(const std::string& json) {
  static const std::regex field(R"re("([a-z_0-9]+)":\s*"((?:[^"\\]|\\.)*)")re");
  std::map<std::string, std::string> out;
  for (auto it = std::sregex_iterator(json.begin(), json.end(), field);
       it != std::sregex_iterator(); ++it) {
    out[(*it)[1].str()] = (*it)[2].str();
  }
  return out;
}

// metadata.json beside a checkpoint describes the same networks, or the files are of different
// runs (copied or moved apart): refused naming the field. A metadata.json older than its
// checkpoint (a kill between the two writes) differs at most in counters and time.
void CheckMetadataBeside(const std::string& path, const pb::Config& c) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const std::filesystem::path md = (dir.empty() ? std::filesystem::path(".") : dir) / kMetadataFile;
  std::ifstream in(md);
  if (!in) return;
  std::stringstream ss;
  ss << in.rdbuf();
  const auto fields = StringFields(ss.str());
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

CheckpointMeta ReadCheckpointMeta(const std::string& path) {
  const Sections s = ReadSections(path);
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
    const int64_t v = std::stoll(line.substr(eq + 1));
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
  CheckMetadataBeside(path, m.config);
  return m;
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
  std::istringstream is(s.at("model"));
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(is);
    sac->Load(&archive);
  } catch (const c10::Error& e) {
    throw Error(ErrorCode::kCorrupt,
                "'" + path + "': model does not load: " + e.what_without_backtrace());
  }
}

void LoadCheckpointActor(const std::string& path, nets::Actor* actor) {
  const Sections s = ReadSections(path);
  CheckSpec(s, (*actor)->spec(), path);
  std::istringstream is(s.at("model"));
  try {
    torch::serialize::InputArchive archive, sub;
    archive.load_from(is);
    archive.read("actor", sub);
    (*actor)->load(sub);
  } catch (const c10::Error& e) {
    throw Error(ErrorCode::kCorrupt,
                "'" + path + "': actor does not load: " + e.what_without_backtrace());
  }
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
