#include "replay/table_file.h"

#include "common/error.h"

namespace skysep::replay {
namespace {
constexpr const char* kMagic = "SKYSEPRT";
constexpr uint32_t kFormat = 1;
}  // namespace

void WriteTableFile(const std::string& path, const SceneBuffer& buffer, Sections extra) {
  buffer.Save(&extra);
  WriteFileAtomic(path, PackSections(kMagic, kFormat, extra));
}

Sections ReadTableFile(const std::string& path, SceneBuffer* buffer) {
  constexpr const char* kHint = " (remove the file to resume with an empty table, which refills)";
  Sections sections;
  try {
    sections = UnpackSections(ReadFile(path), kMagic, kFormat, path);
  } catch (const Error& e) {
    throw Error(e.code(), e.what() + std::string(kHint));
  }
  try {
    buffer->Restore(sections);
  } catch (const Error& e) {
    throw Error(e.code(), "'" + path + "': " + e.what() + kHint);
  }
  for (auto it = sections.begin(); it != sections.end();) {
    it = it->first.rfind("table.", 0) == 0 ? sections.erase(it) : std::next(it);
  }
  return sections;
}

}  // namespace skysep::replay
