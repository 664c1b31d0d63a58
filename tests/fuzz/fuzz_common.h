// What the fuzz targets share: the run whose limits every message is checked against, and the
// encoding of a replay table's sections in a fuzz input (so inputs get past the file checksum).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/checkpoint_file.h"
#include "common/wire_checks.h"
#include "proto/config.pb.h"

namespace skysep::fuzz {

// A zip of stored records as LibTorch's writer lays one out (no alignment padding).
inline std::string StoredZip(const std::vector<std::pair<std::string, std::string>>& records) {
  std::string out, dir;
  const auto put = [](std::string* s, uint64_t v, int n) {
    for (int k = 0; k < n; ++k) s->push_back(static_cast<char>((v >> (8 * k)) & 0xff));
  };
  for (const auto& [name, data] : records) {
    const size_t offset = out.size();
    put(&out, 0x04034b50, 4);
    put(&out, 20, 2), put(&out, 0, 2), put(&out, 0, 2), put(&out, 0, 4), put(&out, 0, 4);
    put(&out, data.size(), 4), put(&out, data.size(), 4);
    put(&out, name.size(), 2), put(&out, 0, 2);
    out += name + data;
    put(&dir, 0x02014b50, 4);
    put(&dir, 20, 2), put(&dir, 20, 2), put(&dir, 0, 2), put(&dir, 0, 2), put(&dir, 0, 4);
    put(&dir, 0, 4), put(&dir, data.size(), 4), put(&dir, data.size(), 4);
    put(&dir, name.size(), 2), put(&dir, 0, 2), put(&dir, 0, 2), put(&dir, 0, 2), put(&dir, 0, 2);
    put(&dir, 0, 4), put(&dir, offset, 4);
    dir += name;
  }
  const size_t cd = out.size();
  out += dir;
  put(&out, 0x06054b50, 4);
  put(&out, 0, 2), put(&out, 0, 2), put(&out, records.size(), 2), put(&out, records.size(), 2);
  put(&out, dir.size(), 4), put(&out, cd, 4), put(&out, 0, 2);
  return out;
}

// The smallest format-1 networks archive: a module holding one float tensor w (2, 3).
inline std::string LegacyArchive() {
  static const char kPkl[] =
      "\x80\x02"
      "c__torch__\nModule\n)\x81}(X\x01\x00\x00\x00"
      "w"
      "ctorch._utils\n_rebuild_tensor_v2\n((X\x07\x00\x00\x00"
      "storage"
      "ctorch\nFloatStorage\nX\x01\x00\x00\x00"
      "0"
      "X\x03\x00\x00\x00"
      "cpu"
      "K\x06"
      "tQ"
      "K\x00"
      "K\x02"
      "K\x03\x86"
      "K\x03"
      "K\x01\x86\x89"
      "ccollections\nOrderedDict\n)RtRub.";
  const std::string pkl(kPkl, sizeof(kPkl) - 1);
  return StoredZip({{"archive/data.pkl", pkl},
                    {"archive/code/__torch__.py",
                     "class Module(Module):\n  __parameters__ = [\"w\", ]\n  __buffers__ = []\n"
                     "  w : Tensor\n"},
                    {"archive/data/0", std::string(24, '\x01')},
                    {"archive/version", "3\n"}});
}

// A small run: 4 aircraft, 10-step episodes, batches of 8, 2 envs per actor.
inline pb::Config SmallRun() {
  pb::Config c;
  c.mutable_env()->set_num_aircraft(4);
  c.mutable_env()->set_episode_steps(10);
  c.mutable_learner()->set_batch_size(8);
  c.mutable_learner()->set_num_learners(2);  // so the learner store's rank checks pass for rank 1
  c.mutable_actor()->set_num_envs(2);
  return c;
}

// The replay table's section names, in the order a fuzz input fills them.
inline const char* const kTableSections[] = {"table.shape", "table.meta", "table.records",
                                             "table.tails", "table.counts"};

// Input -> sections: for each name, a 2-byte little-endian length, then that many bytes (cut at
// the end of the input).
inline Sections DecodeTableSections(const uint8_t* data, size_t size) {
  Sections s;
  size_t pos = 0;
  for (const char* name : kTableSections) {
    if (pos + 2 > size) break;
    const size_t len = data[pos] | (size_t{data[pos + 1]} << 8);
    pos += 2;
    const size_t take = len < size - pos ? len : size - pos;
    s[name] = std::string(reinterpret_cast<const char*>(data + pos), take);
    pos += take;
  }
  return s;
}

inline std::string EncodeTableSections(const Sections& s) {
  std::string out;
  for (const char* name : kTableSections) {
    const auto it = s.find(name);
    const std::string v = it == s.end() ? "" : it->second.substr(0, 65535);
    out += static_cast<char>(v.size() & 0xff);
    out += static_cast<char>(v.size() >> 8);
    out += v;
  }
  return out;
}

}  // namespace skysep::fuzz
