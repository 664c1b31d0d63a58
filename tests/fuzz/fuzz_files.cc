// libFuzzer target: the readers of files a run writes and a resume reads. Byte 0 picks the
// reader: the checkpoint / weights / table container (magic, layout, checksum); the replay
// table's sections (past the checksum, as if the file had been rewritten with a valid one);
// a normstats file; an episodes.csv truncated at a checkpoint of byte 1 % 8 episodes; a run's
// events.csv (resumes and refills); a TensorBoard event file (common/tfevents.h); the tensor
// table of checkpoints and weights (common/tensor_pack.h); a format-1 networks archive as
// `checkpoint upgrade` reads it (learner/legacy_archive.h); a BlueSky scenario file
// (integrations/bluesky/scn.h); tune-mvp's tuned.csv (evaluation/tuned_mvp.h).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <google/protobuf/text_format.h>

#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/sim/normalization.h"
#include "common/sim/params.h"
#include "common/tensor_pack.h"
#include "common/tfevents.h"
#include "evaluation/tuned_mvp.h"
#include "integrations/bluesky/scn.h"
#include "learner/legacy_archive.h"
#include "learner/episode_log.h"
#include "replay/scene_buffer.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace skysep;
  if (size < 2) return 0;
  const std::string rest(reinterpret_cast<const char*>(data + 2), size - 2);
  static const std::string csv = "/tmp/skysep_fuzz_episodes_" + std::to_string(getpid()) + ".csv";
  try {
    switch (data[0] % 10) {
      case 0:
        for (const char* magic : {"SKYSEPCK", "SKYSEPWT", "SKYSEPRT"}) {
          try {
            (void)UnpackSections(rest, magic, 1, "fuzz");
          } catch (const Error&) {
          }
        }
        break;
      case 1: {
        replay::SceneBuffer buffer(4000, 4, data[1] % 2 ? 2 : 0);
        buffer.Restore(fuzz::DecodeTableSections(data + 2, size - 2));
        sim::Rng rng(1);
        (void)buffer.SampleJointSteps(4, &rng);
        (void)buffer.SampleAgentRows(4, &rng);
        break;
      }
      case 2: {
        pb::NormStats stats;
        if (google::protobuf::TextFormat::ParseFromString(rest, &stats)) {
          pb::EnvConfig env;
          sim::Normalizer(stats, sim::ResolveEnvParams(env), "fuzz");
        }
        break;
      }
      case 3: {
        std::ofstream(csv, std::ios::trunc | std::ios::binary) << rest;
        (void)learner::TruncateEpisodeLog(csv, data[1] % 8, 10);
        break;
      }
      case 4: {
        static const std::string dir = "/tmp/skysep_fuzz_events_" + std::to_string(getpid());
        static const bool made = (std::filesystem::create_directories(dir), true);
        (void)made;
        std::ofstream(dir + "/" + learner::kEventLogFile, std::ios::trunc | std::ios::binary)
            << rest;
        for (const auto& e : learner::ReadRunEvents(dir)) {
          if (e.episode < 0 || e.event.empty()) __builtin_trap();  // the reader's contract
        }
        break;
      }
      case 5: {
        static const std::string path = "/tmp/skysep_fuzz_tfevents_" + std::to_string(getpid());
        std::ofstream(path, std::ios::trunc | std::ios::binary) << rest;
        const bool cut_ok = data[1] % 2;
        const tfevents::EventFile f = tfevents::ReadEventFile(path, cut_ok);
        if (f.file_version.empty()) __builtin_trap();  // the reader's contract
        break;
      }
      case 6: {
        // What the listing accepts, the checked read accepts against its own specs.
        std::vector<TensorSpec> specs;
        for (const auto& e : ListTensors(rest, "fuzz")) specs.push_back(e.spec);
        const auto views = ReadTensors(rest, specs, "fuzz");
        for (size_t i = 0; i < views.size(); ++i) {
          if (views[i].size() !=
              static_cast<size_t>(Numel(specs[i].shape)) * DTypeSize(specs[i].dtype))
            __builtin_trap();
        }
        break;
      }
      case 7: {
        for (const auto& [key, v] : learner::ReadLegacyArchive(rest, "fuzz")) {
          if (key.empty()) __builtin_trap();
          const auto& t = v.tensor;
          if (v.kind == learner::LegacyValue::Kind::kTensor &&
              t.bytes.size() != static_cast<size_t>(Numel(t.spec.shape)) * DTypeSize(t.spec.dtype))
            __builtin_trap();
        }
        break;
      }
      case 8: {
        // Whatever it accepts is a scene the simulator can start from.
        const bluesky::ImportedScenario s = bluesky::ParseScn(rest, "fuzz.scn");
        const int n = s.scene.num_aircraft();
        if (n < 1 || n > 1000 || static_cast<int>(s.ids.size()) != n) __builtin_trap();
        for (int i = 0; i < n; ++i) {
          if (!(s.scene.speed[i] > 0)) __builtin_trap();
        }
        break;
      }
      case 9: {
        // Whatever it accepts is rows frontier can use: one per count, each an MVP name.
        const auto rows = evaluation::ParseTunedMvpCsv(rest, "fuzz.csv");
        if (rows.empty()) __builtin_trap();
        for (size_t i = 0; i < rows.size(); ++i) {
          if (rows[i].aircraft < 2 || rows[i].episodes < 1) __builtin_trap();
          if (&evaluation::TunedFor(rows, rows[i].aircraft, "fuzz.csv") != &rows[i])
            __builtin_trap();
        }
        break;
      }
    }
  } catch (const Error&) {
  }
  return 0;
}
