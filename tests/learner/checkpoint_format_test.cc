// Weights are data, never code: the format-2 tensor table in checkpoints, actor files and
// weights messages, the format-1 (TorchScript) files refused by every loader, and
// `checkpoint upgrade` reading them as data. Every crafted file is built here.
#include <caffe2/serialize/inline_container.h>

#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <set>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "common/checkpoint_file.h"
#include "common/config.h"
#include "common/error.h"
#include "tests/testing/errors.h"
#include "common/nets/featurize.h"
#include "common/nets/tensor_io.h"
#include "common/nets/weights.h"
#include "common/sim/normalization.h"
#include "common/sim/params.h"
#include "common/sim/scenario.h"
#include "learner/checkpoint.h"
#include "learner/legacy_archive.h"
#include "learner/sac.h"
#include "tests/fuzz/fuzz_common.h"

namespace skysep::learner {
namespace {
namespace fs = std::filesystem;

using testing::ErrorOf;
using testing::Has;

// A zip as LibTorch writes one (records under archive/, stored, 64-byte aligned).
std::string Zip(const std::vector<std::pair<std::string, std::string>>& records,
                const std::set<std::string>& compressed = {}) {
  std::string out;
  caffe2::serialize::PyTorchStreamWriter w([&](const void* p, size_t n) {
    out.append(static_cast<const char*>(p), n);
    return n;
  });
  for (const auto& [name, data] : records) {
    w.writeRecord(name, data.data(), data.size(), compressed.count(name) > 0);
  }
  w.writeEndOfFile();
  return out;
}

// The records of a LibTorch zip (without the version record its writer adds again).
std::vector<std::pair<std::string, std::string>> Records(const std::string& zip) {
  std::istringstream in(zip);
  caffe2::serialize::PyTorchStreamReader r(&in);
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& name : r.getAllRecords()) {
    if (name == "version" || name == ".data/version") continue;
    auto [ptr, size] = r.getRecord(name);
    out.emplace_back(name, std::string(static_cast<const char*>(ptr.get()), size));
  }
  return out;
}

// A checkpoint file's sections rewritten as format 1 with `model` as its networks.
std::string AsFormat1(Sections s, const std::string& model) {
  s.erase("tensors");
  s["model"] = model;
  return PackSections("SKYSEPCK", 1, s);
}

void Write(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

const fs::path kFixture = fs::path(SKYSEP_SOURCE_DIR) / "tests/data/format1-rel-fnn-actor.skyckpt";

class CheckpointFormatTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("ckfmt_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    config_ = DefaultConfig();
    config_.mutable_learner()->set_architecture(pb::REL_FNN);
    sim::FillProfileDefaults(config_.mutable_env());
    params_ = sim::ResolveEnvParams(config_.env());
    normalizer_ = std::make_unique<sim::Normalizer>(sim::LoadNormalizer(config_.env(), params_));
    featurizer_ = std::make_unique<nets::Featurizer>(pb::REL_FNN, params_, *normalizer_);
    spec_ = featurizer_->Spec(config_.learner());
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<Sac> MakeSac() const {
    return std::make_unique<Sac>(config_.learner(), spec_, nets::PrecisionChoice{false, "test"});
  }
  Batch FixedBatch(uint64_t seed) const {
    std::vector<sim::Scene> a, b;
    for (int k = 0; k < 3; ++k) {
      sim::Rng r1(seed + k), r2(seed + 100 + k);
      a.push_back(sim::GenerateScenario(params_, &r1));
      b.push_back(sim::GenerateScenario(params_, &r2));
    }
    Batch batch;
    batch.obs = featurizer_->AllAircraft(a);
    batch.next_obs = featurizer_->AllAircraft(b);
    const int64_t r = batch.obs.rows();
    torch::manual_seed(seed);
    batch.action = torch::rand({r, 2}) * 2 - 1;
    batch.reward = -torch::rand({r, 1});
    batch.not_done = torch::ones({r, 1});
    return batch;
  }
  // A format-2 checkpoint of `sac` in dir_; returns its path.
  std::string Save(const Sac& sac) const {
    CheckpointMeta meta;
    meta.config = config_;
    meta.normstats = normalizer_->stats();
    meta.counters.updates = sac.updates();
    const std::string path = (dir_ / kCheckpointFile).string();
    SaveCheckpoint(path, meta, sac);
    return path;
  }

  fs::path dir_;
  pb::Config config_;
  sim::EnvParams params_;
  std::unique_ptr<sim::Normalizer> normalizer_;
  std::unique_ptr<nets::Featurizer> featurizer_;
  nets::NetSpec spec_;
};

TEST_F(CheckpointFormatTest, AFullCheckpointRoundTripsNetworksAndOptimiserStates) {
  auto a = MakeSac();
  a->Update(FixedBatch(1));
  a->Update(FixedBatch(2));
  const std::string path = Save(*a);
  // The actor alone, from the full file and from the actor file beside it.
  for (const auto& f : {path, (dir_ / kActorFile).string()}) {
    const LoadedActor loaded = LoadActorFor(f, params_);
    for (const auto& p : a->actor()->named_parameters()) {
      EXPECT_TRUE(torch::equal(p.value(), loaded.actor->named_parameters()[p.key()])) << f;
    }
  }
  EXPECT_TRUE(
      Has(ErrorOf([&] { LoadCheckpointModel((dir_ / kActorFile).string(), MakeSac().get()); },
                  ErrorCode::kInvalidArgument),
          "holds the actor alone"));
  auto b = MakeSac();
  LoadCheckpointModel(path, b.get());
  EXPECT_EQ(b->Checksums(), a->Checksums());
  EXPECT_EQ(b->updates(), 2);
  // The same next step: Adam's moments and step counts came back too.
  torch::manual_seed(7);
  a->Update(FixedBatch(3));
  torch::manual_seed(7);
  b->Update(FixedBatch(3));
  EXPECT_EQ(b->Checksums(), a->Checksums());
}

// Every loader refuses a format-1 file with the way out, and LibTorch's reader never sees it.
TEST_F(CheckpointFormatTest, Format1FilesAreRefusedByEveryLoaderNamingTheUpgrade) {
  const fs::path f = dir_ / kActorFile;
  fs::copy_file(kFixture, f);
  for (const auto& what :
       {ErrorOf([&] { ReadCheckpointMeta(f.string()); }, ErrorCode::kCorrupt),
        ErrorOf([&] { LoadActorFor(f.string(), params_); }, ErrorCode::kCorrupt)}) {
    EXPECT_TRUE(Has(what, "format-1 checkpoint")) << what;
    EXPECT_TRUE(Has(what, "skysep checkpoint upgrade " + f.string())) << what;
  }
  // A weights message in the old form (a TorchScript archive section) likewise.
  nets::Actor actor(spec_);
  std::ostringstream os;
  torch::serialize::OutputArchive archive;
  actor->save(archive);
  archive.save_to(os);
  const std::string old = PackSections(
      "SKYSEPWT", 1, {{"spec", nets::DescribeSpec(actor->spec())}, {"actor", os.str()}});
  EXPECT_TRUE(Has(ErrorOf([&] { nets::ImportActorWeights(old, &actor); }, ErrorCode::kCorrupt),
                  "format version 1"));
}

// The real format-1 file of an earlier build, upgraded: every tensor equal to what LibTorch's
// own reader makes of the same archive.
TEST_F(CheckpointFormatTest, UpgradeReadsARealFormat1ActorAsLibTorchDoes) {
  const fs::path f = dir_ / kActorFile;
  fs::copy_file(kFixture, f);
  const Sections before = UnpackSections(ReadFile(f.string()), "SKYSEPCK", 1, "fixture");
  const std::string said = UpgradeCheckpoint(f.string(), /*keep_backup=*/true);
  EXPECT_TRUE(Has(said, "upgraded to format 2")) << said;
  EXPECT_EQ(ReadFile(f.string() + ".format1"), ReadFile(kFixture.string()));
  const LoadedActor mine = LoadActorFor(f.string(), params_);
  // The sections besides the networks, byte for byte.
  const Sections after = UnpackSections(ReadFile(f.string()), "SKYSEPCK", 2, "upgraded");
  for (const auto& [k, v] : before) {
    if (k != "model") EXPECT_EQ(after.at(k), v) << k;
  }
  // LibTorch's reader on the fixture (ours, known benign: tests only).
  std::istringstream in(before.at("model"));
  torch::serialize::InputArchive archive, sub;
  archive.load_from(in);
  archive.read("actor", sub);
  nets::Actor theirs(mine.actor->spec());
  theirs->load(sub);
  int compared = 0;
  for (const auto& p : theirs->named_parameters()) {
    EXPECT_TRUE(torch::equal(p.value(), mine.actor->named_parameters()[p.key()])) << p.key();
    ++compared;
  }
  EXPECT_EQ(compared, 8);
  // Twice is a no-op.
  EXPECT_TRUE(Has(UpgradeCheckpoint(f.string(), false), "format 2 already"));
}

// A full format-1 checkpoint as the earlier build's Sac::Save wrote it (nested archives per
// network, optimiser states keyed by a pointer string listed in param_groups), made from a
// trained Sac; upgraded, it trains on exactly as the original does.
TEST_F(CheckpointFormatTest, UpgradeOfAFullCheckpointKeepsOptimiserStates) {
  auto a = MakeSac();
  a->Update(FixedBatch(1));
  const std::string path = Save(*a);
  const Sections s = UnpackSections(ReadFile(path), "SKYSEPCK", 2, path);
  // The old archive from the new table: nested by dotted name.
  struct Node {
    std::map<std::string, Node> children;
    std::map<std::string, torch::Tensor> tensors;
  };
  Node root;
  std::map<std::string, std::vector<int64_t>> steps;
  std::map<std::string, std::map<int64_t, std::pair<torch::Tensor, torch::Tensor>>> moments;
  for (const TensorEntry& e : ListTensors(s.at("tensors"), path)) {
    const auto dtype = e.spec.dtype == DType::kInt64 ? torch::kLong : torch::kFloat;
    torch::Tensor t = torch::empty(e.spec.shape, dtype);
    std::memcpy(t.data_ptr(), e.bytes.data(), e.bytes.size());
    const std::string& n = e.spec.name;
    const std::string head = n.substr(0, n.find('.'));
    if (head.size() > 4 && head.substr(head.size() - 4) == "_opt") {
      const std::string rest = n.substr(head.size() + 1);
      if (rest == "step") {
        steps[head].assign(t.data_ptr<int64_t>(), t.data_ptr<int64_t>() + t.numel());
      } else {
        const int64_t i = std::stoll(rest.substr(0, rest.find('.')));
        auto& m = moments[head][i];
        (rest.find("exp_avg_sq") != std::string::npos ? m.second : m.first) = t;
      }
      continue;
    }
    Node* node = &root;
    size_t at = 0;
    for (size_t dot; (dot = n.find('.', at)) != std::string::npos; at = dot + 1) {
      node = &node->children[n.substr(at, dot - at)];
    }
    node->tensors[n.substr(at)] = t;
  }
  std::function<void(const Node&, torch::serialize::OutputArchive*)> write =
      [&](const Node& node, torch::serialize::OutputArchive* out) {
        for (const auto& [k, t] : node.tensors) out->write(k, t);
        for (const auto& [k, child] : node.children) {
          torch::serialize::OutputArchive sub;
          write(child, &sub);
          out->write(k, sub);
        }
      };
  torch::serialize::OutputArchive archive;
  write(root, &archive);
  for (const auto& [opt, st] : steps) {
    torch::serialize::OutputArchive o, state, groups, group0;
    o.write("pytorch_version", c10::IValue(std::string("1.5.0")));
    group0.write("params/size", torch::tensor({static_cast<int64_t>(st.size())}), true);
    for (size_t i = 0; i < st.size(); ++i) {
      const std::string key = "0x55d0" + std::to_string(1000 + i);
      group0.write("params/" + std::to_string(i), c10::IValue(key));
      if (st[i] == 0) continue;  // Adam had no state for it yet
      torch::serialize::OutputArchive one;
      one.write("step", c10::IValue(st[i]));
      one.write("exp_avg", moments[opt][static_cast<int64_t>(i)].first, true);
      one.write("exp_avg_sq", moments[opt][static_cast<int64_t>(i)].second, true);
      state.write(key, one);
    }
    group0.write("lr", c10::IValue(3e-4));
    groups.write("param_groups/size", torch::tensor({int64_t{1}}), true);
    groups.write("param_groups/0", group0);
    o.write("state", state);
    o.write("param_groups", groups);
    archive.write(opt, o);
  }
  std::ostringstream os;
  archive.save_to(os);
  Write(path, AsFormat1(s, os.str()));
  fs::remove(dir_ / kActorFile);
  ErrorOf([&] { LoadCheckpointModel(path, MakeSac().get()); }, ErrorCode::kCorrupt);
  UpgradeCheckpoint(path, false);
  auto b = MakeSac();
  LoadCheckpointModel(path, b.get());
  EXPECT_EQ(b->Checksums(), a->Checksums());
  torch::manual_seed(9);
  a->Update(FixedBatch(4));
  torch::manual_seed(9);
  b->Update(FixedBatch(4));
  EXPECT_EQ(b->Checksums(), a->Checksums());
}

// The probe's crafted files: code in the archive, a global that is not data, sizes that lie,
// tensors out of bounds, int64 or misshapen weights. Each refused with what is wrong, nothing
// written, no LibTorch reader involved.
class CraftedArchiveTest : public CheckpointFormatTest {
 protected:
  void SetUp() override {
    CheckpointFormatTest::SetUp();
    sections_ = UnpackSections(ReadFile(kFixture.string()), "SKYSEPCK", 1, "fixture");
    records_ = Records(sections_.at("model"));
  }
  // The fixture with its records changed by `edit`, upgraded: the error's text.
  std::string Upgrade(
      const std::function<void(std::vector<std::pair<std::string, std::string>>*)>& edit,
      const std::set<std::string>& compressed = {}) {
    auto r = records_;
    edit(&r);
    const fs::path f = dir_ / kActorFile;
    Write(f, AsFormat1(sections_, Zip(r, compressed)));
    const std::string before = ReadFile(f.string());
    const std::string what =
        ErrorOf([&] { UpgradeCheckpoint(f.string(), true); }, ErrorCode::kCorrupt);
    EXPECT_TRUE(ReadFile(f.string()) == before) << "the file changed";
    EXPECT_FALSE(fs::exists(f.string() + ".format1"));
    return what;
  }
  static std::string& Record(std::vector<std::pair<std::string, std::string>>* r,
                             const std::string& name) {
    for (auto& [n, d] : *r) {
      if (n == name) return d;
    }
    ADD_FAILURE() << "no record " << name;
    static std::string none;
    return none;
  }
  Sections sections_;
  std::vector<std::pair<std::string, std::string>> records_;
};

TEST_F(CraftedArchiveTest, TheFixtureItselfUpgrades) {
  const fs::path f = dir_ / kActorFile;
  Write(f, AsFormat1(sections_, Zip(records_, {"code/__torch__.py"})));
  EXPECT_TRUE(Has(UpgradeCheckpoint(f.string(), false), "upgraded"));
}

TEST_F(CraftedArchiveTest, CodeInTheArchiveIsRefused) {
  const std::string setstate =
      "class Module(Module):\n  __parameters__ = []\n  __buffers__ = []\n"
      "  def __setstate__(self, state: Tuple[int]):\n    torch.save(state, \"/tmp/pwned\")\n";
  for (const bool deflate : {false, true}) {
    const std::string what =
        Upgrade([&](auto* r) { Record(r, "code/__torch__.py") = setstate; },
                deflate ? std::set<std::string>{"code/__torch__.py"} : std::set<std::string>{});
    EXPECT_TRUE(Has(what, "holds code")) << what;
    EXPECT_TRUE(Has(what, "def __setstate__")) << what;
  }
  EXPECT_TRUE(Has(Upgrade([&](auto* r) {
                    Record(r, "code/__torch__.py") += "  x = torch.ops.aten.sleep(1000)\n";
                  }),
                  "holds code"));
  EXPECT_FALSE(fs::exists("/tmp/pwned"));
}

TEST_F(CraftedArchiveTest, GlobalsThatAreNotDataAreRefused) {
  for (const std::string global :
       {"os\nsystem\n", "builtins\neval\n", "torch\nload\n", "__torch__.evil\nModule\n"}) {
    const std::string what = Upgrade([&](auto* r) {
      std::string& pkl = Record(r, "data.pkl");
      // The first GLOBAL (the root module's class) replaced.
      const size_t at = pkl.find("c__torch__\nModule\n");
      ASSERT_NE(at, std::string::npos);
      pkl.replace(at, std::strlen("c__torch__\nModule\n"), "c" + global);
    });
    EXPECT_TRUE(Has(what, "which is not data")) << what;
  }
}

TEST_F(CraftedArchiveTest, StorageAndTensorSizesAreCheckedAgainstTheRecords) {
  // The first storage (fc1.weight, 4,608 floats) declared at 2^30 elements.
  std::string what = Upgrade([&](auto* r) {
    std::string& pkl = Record(r, "data.pkl");
    const size_t at =
        pkl.find(std::string("X\x03\x00\x00\x00"
                             "cpu",
                             8));
    ASSERT_NE(at, std::string::npos);
    const size_t num = at + 8 + 2;  // after BINPUT n: the numel opcode
    ASSERT_EQ(pkl[num], 'M');
    pkl.replace(num, 3, std::string("J\x00\x00\x00\x40", 5));
  });
  EXPECT_TRUE(Has(what, "declares storage '0' of 1073741824 elements")) << what;
  // A record shorter than its storage.
  what = Upgrade([&](auto* r) { Record(r, "data/0").resize(100); });
  EXPECT_TRUE(Has(what, "its record holds 100 bytes")) << what;
  // A tensor's offset past its storage's end.
  what = Upgrade([&](auto* r) {
    std::string& pkl = Record(r, "data.pkl");
    const size_t q = pkl.find('Q');
    ASSERT_NE(q, std::string::npos);
    const size_t off = q + 3;  // BINPERSID, BINPUT n, then the offset
    ASSERT_EQ(pkl[off], 'K');
    pkl.replace(off, 2, std::string("J\x00\x10\x00\x00", 5));
  });
  EXPECT_TRUE(Has(what, "outside its storage")) << what;
}

TEST_F(CraftedArchiveTest, Int64OrMisshapenWeightsAreRefusedNamingTheTensor) {
  // Every storage made int64 (the class is one memoised GLOBAL), each record twice as long.
  std::string what = Upgrade([&](auto* r) {
    std::string& pkl = Record(r, "data.pkl");
    const size_t at = pkl.find("ctorch\nFloatStorage\n");
    ASSERT_NE(at, std::string::npos);
    pkl.replace(at, std::strlen("ctorch\nFloatStorage\n"), "ctorch\nLongStorage\n");
    for (auto& [name, data] : *r) {
      if (name.rfind("data/", 0) == 0) data.resize(data.size() * 2);
    }
  });
  EXPECT_TRUE(Has(what, "int64")) << what;
  EXPECT_TRUE(Has(what, "actor.")) << what;
}

TEST_F(CraftedArchiveTest, DamagedZipsAreRefused) {
  const fs::path f = dir_ / kActorFile;
  const std::string zip = Zip(records_);
  for (size_t cut : {size_t{0}, size_t{10}, zip.size() / 2, zip.size() - 1}) {
    Write(f, AsFormat1(sections_, zip.substr(0, cut)));
    ErrorOf([&] { UpgradeCheckpoint(f.string(), false); }, ErrorCode::kCorrupt);
  }
  Write(f, AsFormat1(sections_, std::string(4096, 'P')));
  EXPECT_TRUE(Has(ErrorOf([&] { UpgradeCheckpoint(f.string(), false); }, ErrorCode::kCorrupt),
                  "not a zip"));
}

// Weights messages and checkpoint tensors: a wrong shape, int64 values or a NaN are refused
// with the tensor's name, and the actor keeps its weights.
TEST_F(CheckpointFormatTest, WeightsThatDoNotFitAreRefusedAndTheActorKeepsItsOwn) {
  nets::Actor a(spec_), b(spec_);
  std::vector<torch::Tensor> before;
  for (const auto& p : b->parameters()) before.push_back(p.detach().clone());
  std::vector<nets::NamedTensor> t;
  nets::AppendModuleTensors(*a, "", &t);
  const auto blob = [&](const std::vector<nets::NamedTensor>& tensors) {
    return PackSections(
        "SKYSEPWT", 2,
        {{"spec", nets::DescribeSpec(a->spec())}, {"tensors", nets::PackNamedTensors(tensors)}});
  };
  auto wrong_shape = t;
  wrong_shape[0].tensor = torch::zeros({3, 3});
  EXPECT_TRUE(Has(ErrorOf([&] { nets::ImportActorWeights(blob(wrong_shape), &b); },
                          ErrorCode::kInvalidArgument),
                  "this network's is " + t[0].name));
  auto int64 = t;
  int64[1].tensor = t[1].tensor.to(torch::kLong);
  EXPECT_TRUE(
      Has(ErrorOf([&] { nets::ImportActorWeights(blob(int64), &b); }, ErrorCode::kInvalidArgument),
          "int64"));
  auto nan = t;
  nan[2].tensor = t[2].tensor.clone();
  nan[2].tensor.view({-1})[0] = std::nan("");
  EXPECT_TRUE(
      Has(ErrorOf([&] { nets::ImportActorWeights(blob(nan), &b); }, ErrorCode::kInvalidArgument),
          "'" + t[2].name + "' is not finite"));
  size_t k = 0;
  for (const auto& p : b->parameters()) EXPECT_TRUE(torch::equal(p, before[k++]));
  nets::ImportActorWeights(blob(t), &b);
  EXPECT_TRUE(torch::equal(b->parameters()[0], a->parameters()[0]));
}

// The config inside a checkpoint is held to the limits of any config, and metadata.json is
// read without recursion and bounded.
TEST_F(CheckpointFormatTest, ACheckpointsConfigAndMetadataAreValidated) {
  auto a = MakeSac();
  const std::string path = Save(*a);
  Sections s = UnpackSections(ReadFile(path), "SKYSEPCK", 2, path);
  const size_t at = s["config"].find("hidden: 256");
  ASSERT_NE(at, std::string::npos);
  s["config"].replace(at, 11, "hidden: 30000");
  Write(path, PackSections("SKYSEPCK", 2, s));
  const std::string what = ErrorOf([&] { ReadCheckpointMeta(path); }, ErrorCode::kCorrupt);
  EXPECT_TRUE(Has(what, "learner.hidden = 30000")) << what;
  Save(*a);
  const fs::path md = dir_ / kMetadataFile;
  std::string json = ReadFile(md.string());
  // A long string value (no recursion: this crashed the regex reader at 200 KB) under the bound.
  std::string long_value(60000, 'a');
  for (size_t i = 0; i < long_value.size(); i += 3) long_value[i] = '\\';
  Write(md, "{\n  \"note\": \"" + long_value + "\",\n" + json.substr(2));
  EXPECT_NO_THROW(ReadCheckpointMeta(path));
  Write(md, "{\n  \"note\": \"" + std::string(200000, 'a') + "\",\n" + json.substr(2));
  EXPECT_TRUE(Has(ErrorOf([&] { ReadCheckpointMeta(path); }, ErrorCode::kCorrupt), "bytes, over"));
  // A field that disagrees is still found.
  std::string other = json;
  other.replace(other.find("\"rel-fnn\""), 9, "\"abs-fnn\"");
  Write(md, other);
  EXPECT_TRUE(Has(ErrorOf([&] { ReadCheckpointMeta(path); }, ErrorCode::kCorrupt),
                  "architecture = abs-fnn"));
}

// The fuzzer's seed (tests/fuzz/fuzz_common.h) is a valid archive, so mutations start inside.
TEST(LegacyArchiveTest, TheFuzzSeedIsAValidArchive) {
  const auto values = ReadLegacyArchive(fuzz::LegacyArchive(), "seed");
  ASSERT_EQ(values.size(), 1u);
  const LegacyValue& w = values.at("w");
  EXPECT_EQ(w.kind, LegacyValue::Kind::kTensor);
  EXPECT_EQ(w.tensor.spec.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(w.tensor.bytes, std::string(24, '\x01'));
}

}  // namespace
}  // namespace skysep::learner
