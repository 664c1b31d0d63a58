// What the fuzz targets share: the run whose limits every message is checked against, and the
// encoding of a replay table's sections in a fuzz input (so inputs get past the file checksum).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/checkpoint_file.h"
#include "common/wire_checks.h"
#include "proto/config.pb.h"

namespace skysep::fuzz {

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
