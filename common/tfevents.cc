#include "common/tfevents.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <sstream>

#include <fmt/format.h>

#include "common/checkpoint_file.h"
#include "common/error.h"
#include "proto/tensorboard.pb.h"

namespace skysep::tfevents {

namespace {

constexpr const char* kFileVersion = "brain.Event:2";
constexpr const char* kPrefix = "events.out.tfevents.";

std::array<uint32_t, 256> MakeTable() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1U) ? (c >> 1) ^ 0x82F63B78U : c >> 1;
    t[i] = c;
  }
  return t;
}

void PutLe(std::string* out, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

uint64_t GetLe(const char* p, int bytes) {
  uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

}  // namespace

uint32_t Crc32c(std::string_view data) {
  static const std::array<uint32_t, 256> table = MakeTable();
  uint32_t c = 0xFFFFFFFFU;
  for (unsigned char b : data) c = table[(c ^ b) & 0xFFU] ^ (c >> 8);
  return c ^ 0xFFFFFFFFU;
}

uint32_t MaskCrc(uint32_t crc) { return ((crc >> 15) | (crc << 17)) + 0xa282ead8U; }

std::string FrameRecord(std::string_view data) {
  std::string out;
  out.reserve(data.size() + 16);
  PutLe(&out, data.size(), 8);
  PutLe(&out, MaskCrc(Crc32c(out)), 4);
  out.append(data);
  PutLe(&out, MaskCrc(Crc32c(data)), 4);
  return out;
}

std::string EventFileName(double wall_time) {
  std::array<char, 256> host{};
  if (gethostname(host.data(), host.size() - 1) != 0 || host[0] == '\0') {
    std::strcpy(host.data(), "localhost");
  }
  return fmt::format("{}{}.{}", kPrefix, static_cast<int64_t>(wall_time), host.data());
}

EventWriter::EventWriter(const std::string& path, double wall_time) : path_(path) {
  if (std::filesystem::exists(path)) {
    throw Error(ErrorCode::kIo, fmt::format("event file '{}' exists already: an event file is "
                                            "written once",
                                            path));
  }
  CreateRegularFile(path, true);
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) throw Error(ErrorCode::kIo, fmt::format("cannot write event file '{}'", path));
  tb::Event e;
  e.set_wall_time(wall_time);
  e.set_file_version(kFileVersion);
  WriteRecord(e.SerializeAsString());
  Flush();
}

void EventWriter::WriteRecord(const std::string& data) {
  out_ << FrameRecord(data);
  if (!out_) throw Error(ErrorCode::kIo, fmt::format("writing event file '{}' failed", path_));
}

void EventWriter::Write(const Scalar& s) {
  tb::Event e;
  e.set_wall_time(s.wall_time);
  e.set_step(s.step);
  tb::SummaryValue* v = e.mutable_summary()->add_value();
  v->set_tag(s.tag);
  v->set_simple_value(s.value);
  WriteRecord(e.SerializeAsString());
}

void EventWriter::Flush() {
  out_.flush();
  if (!out_) throw Error(ErrorCode::kIo, fmt::format("writing event file '{}' failed", path_));
}

EventFile ReadEventFile(const std::string& path, bool allow_cut_tail) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kNotFound, fmt::format("event file '{}' not found", path));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  EventFile file;
  size_t off = 0;
  const auto corrupt = [&](const std::string& why) {
    throw Error(ErrorCode::kCorrupt,
                fmt::format("event file '{}': the record at byte {}: {}", path, off, why));
  };
  while (off < bytes.size()) {
    const size_t left = bytes.size() - off;
    if (left < 12) {
      if (allow_cut_tail) break;
      corrupt(fmt::format("{} bytes left, a record header needs 12", left));
    }
    const uint64_t len = GetLe(bytes.data() + off, 8);
    const auto len_crc = static_cast<uint32_t>(GetLe(bytes.data() + off + 8, 4));
    if (len_crc != MaskCrc(Crc32c(std::string_view(bytes.data() + off, 8)))) {
      corrupt("the length's CRC does not match");
    }
    if (len > left - 12 || left - 12 - len < 4) {
      if (allow_cut_tail) break;
      corrupt(fmt::format("length {} runs past the end of the file ({} bytes left)", len, left));
    }
    const std::string_view data(bytes.data() + off + 12, len);
    const auto data_crc = static_cast<uint32_t>(GetLe(bytes.data() + off + 12 + len, 4));
    if (data_crc != MaskCrc(Crc32c(data))) corrupt("the data's CRC does not match");
    tb::Event e;
    if (!e.ParseFromArray(data.data(), static_cast<int>(data.size()))) {
      corrupt("the data is not an Event message");
    }
    if (e.what_case() == tb::Event::kFileVersion) {
      if (off == 0) {
        file.file_version = e.file_version();
        file.file_wall_time = e.wall_time();
      }
    } else if (e.what_case() == tb::Event::kSummary) {
      for (const auto& v : e.summary().value()) {
        file.scalars.push_back({v.tag(), e.step(), v.simple_value(), e.wall_time()});
      }
    }
    off += 12 + len + 4;
  }
  if (file.file_version.empty()) {
    off = 0;
    corrupt(fmt::format("no file_version record first (want '{}')", kFileVersion));
  }
  return file;
}

std::vector<std::string> ListEventFiles(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return out;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && name.rfind(kPrefix, 0) == 0)
      out.push_back(entry.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace skysep::tfevents
