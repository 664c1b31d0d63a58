// A checksummed container of named byte sections, for checkpoints and weight blobs.
//
// Layout: magic (8 bytes), format version (u32), section count (u32), then per section a
// name (u32 length + bytes) and data (u64 length + bytes), then the FNV-1a 64 hash of
// everything before it. Little-endian.
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace skysep {

using Sections = std::map<std::string, std::string>;

// FNV-1a, 64 bit.
uint64_t Fnv1a64(const void* data, size_t size, uint64_t seed = 0xcbf29ce484222325ULL);

std::string PackSections(const std::string& magic, uint32_t version, const Sections& sections);
// Throws Error(kCorrupt) naming `source` when the magic, version, layout or checksum is wrong.
Sections UnpackSections(const std::string& bytes, const std::string& magic, uint32_t version,
                        const std::string& source);

// Writes atomically: `path`.tmp, fsync, rename. On failure the temporary is removed, `path` is
// unchanged, and Error(kIo) names the file and the reason (a full disk as such).
void WriteFileAtomic(const std::string& path, const std::string& bytes);
// Throws Error(kNotFound / kIo).
std::string ReadFile(const std::string& path);

}  // namespace skysep
