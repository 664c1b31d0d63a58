#include "common/nets/weights.h"

#include <sstream>

#include "common/checkpoint_file.h"
#include "common/error.h"

namespace skysep::nets {

namespace {
constexpr const char* kWeightsMagic = "SKYSEPWT";
constexpr uint32_t kWeightsFormat = 1;

}  // namespace

std::string ExportActorWeights(const Actor& actor, uint64_t version) {
  std::ostringstream os;
  torch::serialize::OutputArchive archive;
  actor->save(archive);
  archive.save_to(os);
  return PackSections(kWeightsMagic, kWeightsFormat,
                      {{"spec", DescribeSpec(actor->spec())},
                       {"version", std::to_string(version)},
                       {"actor", os.str()}});
}

uint64_t ImportActorWeights(const std::string& blob, Actor* actor) {
  const Sections s = UnpackSections(blob, kWeightsMagic, kWeightsFormat, "weights");
  for (const char* key : {"spec", "version", "actor"}) {
    if (!s.count(key)) throw Error(ErrorCode::kCorrupt, std::string("weights: no '") + key + "' section");
  }
  const std::string want = DescribeSpec((*actor)->spec());
  if (s.at("spec") != want) {
    throw Error(ErrorCode::kInvalidArgument,
                "weights are for " + s.at("spec") + ", this policy is " + want);
  }
  std::istringstream is(s.at("actor"));
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(is);
    (*actor)->load(archive);
  } catch (const c10::Error& e) {
    throw Error(ErrorCode::kCorrupt, std::string("weights: cannot load the actor: ") + e.what_without_backtrace());
  }
  return std::stoull(s.at("version"));
}

}  // namespace skysep::nets
