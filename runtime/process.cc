#include <sys/prctl.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <thread>

#include <fmt/format.h>
#include <google/protobuf/text_format.h>

#include "common/config.h"
#include "common/checkpoint_file.h"
#include "common/dds.h"
#include "common/log.h"
#include "common/run_lock.h"
#include "runtime/credentials.h"
#include "runtime/processes.h"

namespace skysep::runtime {

void NameProcess(const std::string& role) {
  const std::string name = ("skysep-" + role).substr(0, 15);
  prctl(PR_SET_NAME, name.c_str(), 0, 0, 0);
}

std::unique_ptr<dds::Participant> JoinRun(const pb::Config& c, const RunPlan& plan, Role role) {
  return std::make_unique<dds::Participant>(
      DomainId(c.transport(), c.run().run_id()), c.transport().dds_config_file(),
      plan.max_sample_bytes, RunCredentials(c, c.run().run_id(), std::string(RoleName(role))));
}

int EndWithin(int code, std::chrono::seconds limit, const std::string& role) {
  std::thread([code, limit, role] {
    std::this_thread::sleep_for(limit);
    auto logger = log::Get(role);
    logger->error(
        "{}: the DDS teardown did not finish within {} s of the outputs being written (a known "
        "Cyclone DDS 0.10.2 hang after failed security handshakes, docs/security.md); exiting "
        "with status {} without it",
        role, limit.count(), code);
    logger->flush();
    std::_Exit(code);
  }).detach();
  return code;
}

void WriteLedger(const RunPaths& run, const std::string& name, const google::protobuf::Message& m) {
  PrepareRunDir(run.dir);
  const std::filesystem::path path = run.File(name);
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    const auto written = std::filesystem::last_write_time(path, ec);
    const auto sys = std::chrono::time_point_cast<std::chrono::seconds>(
        written - std::filesystem::file_time_type::clock::now() + std::chrono::system_clock::now());
    const std::time_t t = std::chrono::system_clock::to_time_t(sys);
    char utc[32];
    std::strftime(utc, sizeof utc, "%Y%m%dT%H%M%SZ", std::gmtime(&t));
    const std::filesystem::path dir = run.ledgers;
    std::filesystem::create_directories(dir, ec);
    const std::string stem = path.stem().string();
    std::filesystem::rename(path, dir / fmt::format("{}.{}.txtpb", stem, utc), ec);
  }
  std::string text;
  google::protobuf::TextFormat::PrintToString(m, &text);
  WriteFileAtomic(path.string(), text);
}

}  // namespace skysep::runtime
