// libFuzzer target: the config text parser, `--set` overrides and validation. The input's
// lines before a line "--" are overrides (section.field=value); the rest is a config file.
#include <cstddef>
#include <cstdint>
#include <string>

#include "cli/validate.h"
#include "common/config.h"
#include "common/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace skysep;
  const std::string in(reinterpret_cast<const char*>(data), size);
  const size_t split = in.find("\n--\n");
  const std::string overrides = split == std::string::npos ? "" : in.substr(0, split);
  const std::string text = split == std::string::npos ? in : in.substr(split + 4);
  try {
    pb::Config c = ParseConfigText(text, "fuzz.txtpb");
    size_t start = 0;
    while (start < overrides.size()) {
      const size_t end = overrides.find('\n', start);
      ApplyOverride(&c, overrides.substr(start, end == std::string::npos ? end : end - start));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    cli::ValidateConfig(c, cli::ConfigScope::kTraining);
    (void)ConfigToText(c);
  } catch (const Error&) {
    // A clear error is the expected outcome of bad input; anything else aborts the fuzzer.
  }
  return 0;
}
