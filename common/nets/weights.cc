#include "common/nets/weights.h"

#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/nets/tensor_io.h"

namespace skysep::nets {

namespace {
constexpr const char* kWeightsMagic = "SKYSEPWT";
// 1: a TorchScript archive (can run code when loaded; no longer read). 2: the tensor table.
constexpr uint32_t kWeightsFormat = 2;

// The first parameter of `actor` with a non-finite value; "" when there is none.
std::string NonFiniteParameter(const Actor& actor) {
  torch::NoGradGuard g;
  for (const auto& p : actor->named_parameters()) {
    if (!torch::isfinite(p.value()).all().item<bool>()) return p.key();
  }
  return "";
}

std::vector<NamedTensor> ActorTensors(const Actor& actor) {
  std::vector<NamedTensor> t;
  AppendModuleTensors(*actor, "", &t);
  return t;
}

}  // namespace

std::string ExportActorWeights(const Actor& actor) {
  if (const std::string bad = NonFiniteParameter(actor); !bad.empty()) {
    throw Error(ErrorCode::kDiverged,
                "not exporting actor weights: parameter '" + bad + "' is not finite");
  }
  return PackSections(
      kWeightsMagic, kWeightsFormat,
      {{"spec", DescribeSpec(actor->spec())}, {"tensors", PackNamedTensors(ActorTensors(actor))}});
}

void ImportActorWeights(const std::string& blob, Actor* actor) {
  const SectionViews s = ViewSections(blob, kWeightsMagic, kWeightsFormat, "weights");
  for (const char* key : {"spec", "tensors"}) {
    if (!s.count(key))
      throw Error(ErrorCode::kCorrupt, std::string("weights: no '") + key + "' section");
  }
  const std::string want = DescribeSpec((*actor)->spec());
  if (s.at("spec") != want) {
    throw Error(ErrorCode::kInvalidArgument,
                "weights are for " + std::string(s.at("spec")) + ", this policy is " + want);
  }
  LoadNamedTensors(s.at("tensors"), ActorTensors(*actor), "weights");
}

}  // namespace skysep::nets
