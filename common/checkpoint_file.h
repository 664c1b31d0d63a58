// A checksummed container of named byte sections, for checkpoints and weight blobs.
//
// Layout: magic (8 bytes), format version (u32), section count (u32), then per section a
// name (u32 length + bytes) and data (u64 length + bytes), then the FNV-1a 64 hash of
// everything before it. Little-endian.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace skysep {

using Sections = std::map<std::string, std::string>;
// Sections as views into bytes someone else owns (a mapped file, the caller's buffers).
using SectionViews = std::map<std::string, std::string_view>;

// A section whose data is the concatenation of pieces the caller owns, so a large one (a
// replay table's records) is written without being copied into one string first.
struct SectionPieces {
  std::string name;
  std::vector<std::string_view> pieces;
};

// FNV-1a, 64 bit.
uint64_t Fnv1a64(const void* data, size_t size, uint64_t seed = 0xcbf29ce484222325ULL);

std::string PackSections(const std::string& magic, uint32_t version, const Sections& sections);
// Throws Error(kCorrupt) naming `source` when the magic, version, layout or checksum is wrong.
Sections UnpackSections(const std::string& bytes, const std::string& magic, uint32_t version,
                        const std::string& source);
// As UnpackSections, without copying: the views point into `bytes`.
SectionViews ViewSections(std::string_view bytes, const std::string& magic, uint32_t version,
                          const std::string& source);

// Writes atomically: `path`.tmp, fsync, rename. On failure the temporary is removed, `path` is
// unchanged, and Error(kIo) names the file and the reason (a full disk as such).
void WriteFileAtomic(const std::string& path, const std::string& bytes);
// Writes the bytes PackSections would (sections in name order), as WriteFileAtomic does, streaming
// each section's pieces to the file: memory use does not grow with the sections' size. Throws
// Error(kInvalidArgument) for a name given twice.
void WriteSectionsAtomic(const std::string& path, const std::string& magic, uint32_t version,
                         std::vector<SectionPieces> sections);
// Throws Error(kNotFound / kIo), and Error(kInvalidArgument) for a path that is not a regular
// file (a device or a FIFO would never end).
std::string ReadFile(const std::string& path);

// A small file a user names (a config, a DDS XML file, a token): a regular file of at most
// `max_bytes`, read whole. A device (/dev/zero), a FIFO or a directory is refused before it is
// read, so it can neither exhaust memory nor block. Errors name `what` (e.g. "--config =
// 'run.txtpb'"): Error(kNotFound) for a missing file, Error(kInvalidArgument) otherwise.
std::string ReadBoundedFile(const std::string& path, const std::string& what, size_t max_bytes);

// Creates `path` when missing (emptied with `truncate`) without following a link, for a file a
// run then writes through a stream: a link there is refused with Error(kUnavailable) naming it,
// any other failure is Error(kIo).
void CreateRegularFile(const std::string& path, bool truncate);

// A file mapped read-only, for reading a large one without a copy in memory. Throws
// Error(kNotFound / kIo) naming it.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::string_view bytes() const { return {static_cast<const char*>(data_), size_}; }

 private:
  void* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace skysep
