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
  Sections sections = UnpackSections(ReadFile(path), kMagic, kFormat, path);
  try {
    buffer->Restore(sections);
  } catch (const Error& e) {
    throw Error(e.code(), "'" + path + "': " + e.what());
  }
  for (auto it = sections.begin(); it != sections.end();) {
    it = it->first.rfind("table.", 0) == 0 ? sections.erase(it) : std::next(it);
  }
  return sections;
}

}  // namespace skysep::replay
