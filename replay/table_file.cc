#include "replay/table_file.h"

#include <optional>
#include <vector>

#include "common/error.h"

namespace skysep::replay {
namespace {
constexpr const char* kMagic = "SKYSEPRT";
constexpr uint32_t kFormat = 1;
}  // namespace

void WriteTableFile(const std::string& path, const SceneBuffer& buffer, Sections extra) {
  // The records go from the buffer's memory to the file: a snapshot allocates no copy of the
  // table (with page decay off, such a copy would stay in the process's footprint).
  SectionPieces records;
  buffer.Save(&extra, &records);
  std::vector<SectionPieces> sections;
  sections.reserve(extra.size() + 1);
  for (const auto& [name, data] : extra) sections.push_back({name, {data}});
  sections.push_back(std::move(records));
  WriteSectionsAtomic(path, kMagic, kFormat, std::move(sections));
}

Sections ReadTableFile(const std::string& path, SceneBuffer* buffer) {
  constexpr const char* kHint = " (remove the file to resume with an empty table, which refills)";
  // Mapped, not read: the records are copied once, from the file's pages into the buffer.
  std::optional<MappedFile> file;
  SectionViews sections;
  try {
    file.emplace(path);
    sections = ViewSections(file->bytes(), kMagic, kFormat, path);
  } catch (const Error& e) {
    throw Error(e.code(), e.what() + std::string(kHint));
  }
  try {
    buffer->Restore(sections);
  } catch (const Error& e) {
    throw Error(e.code(), "'" + path + "': " + e.what() + kHint);
  }
  Sections extra;
  for (const auto& [name, data] : sections) {
    if (name.rfind("table.", 0) != 0) extra.emplace(name, std::string(data));
  }
  return extra;
}

}  // namespace skysep::replay
