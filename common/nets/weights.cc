#include "common/nets/weights.h"

#include <sstream>

#include "common/checkpoint_file.h"
#include "common/error.h"

namespace skysep::nets {

namespace {
constexpr const char* kWeightsMagic = "SKYSEPWT";
constexpr uint32_t kWeightsFormat = 1;

// The first parameter of `actor` with a non-finite value; "" when there is none.
std::string NonFiniteParameter(const Actor& actor) {
  torch::NoGradGuard g;
  for (const auto& p : actor->named_parameters()) {
    if (!torch::isfinite(p.value()).all().item<bool>()) return p.key();
  }
  return "";
}

}  // namespace

std::string ExportActorWeights(const Actor& actor) {
  if (const std::string bad = NonFiniteParameter(actor); !bad.empty()) {
    throw Error(ErrorCode::kDiverged,
                "not exporting actor weights: parameter '" + bad + "' is not finite");
  }
  std::ostringstream os;
  torch::serialize::OutputArchive archive;
  actor->save(archive);
  archive.save_to(os);
  return PackSections(kWeightsMagic, kWeightsFormat,
                      {{"spec", DescribeSpec(actor->spec())}, {"actor", os.str()}});
}

void ImportActorWeights(const std::string& blob, Actor* actor) {
  const Sections s = UnpackSections(blob, kWeightsMagic, kWeightsFormat, "weights");
  for (const char* key : {"spec", "actor"}) {
    if (!s.count(key))
      throw Error(ErrorCode::kCorrupt, std::string("weights: no '") + key + "' section");
  }
  const std::string want = DescribeSpec((*actor)->spec());
  if (s.at("spec") != want) {
    throw Error(ErrorCode::kInvalidArgument,
                "weights are for " + s.at("spec") + ", this policy is " + want);
  }
  // What the actor holds now, put back when the new weights fail to load or are not finite.
  std::vector<std::pair<torch::Tensor, torch::Tensor>> saved;  // (live, copy)
  {
    torch::NoGradGuard g;
    for (auto& p : (*actor)->parameters()) saved.emplace_back(p, p.detach().clone());
    for (auto& b : (*actor)->buffers()) saved.emplace_back(b, b.detach().clone());
  }
  const auto restore = [&] {
    torch::NoGradGuard g;
    for (auto& [live, copy] : saved) live.copy_(copy);
  };
  std::istringstream is(s.at("actor"));
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(is);
    (*actor)->load(archive);
  } catch (const c10::Error& e) {
    restore();
    throw Error(ErrorCode::kCorrupt,
                std::string("weights: cannot load the actor: ") + e.what_without_backtrace());
  }
  if (const std::string bad = NonFiniteParameter(*actor); !bad.empty()) {
    restore();
    throw Error(ErrorCode::kInvalidArgument, "weights: parameter '" + bad + "' is not finite");
  }
}

}  // namespace skysep::nets
