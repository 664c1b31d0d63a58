// JSON text for the files skysep writes (eval --json, metadata.json).
#pragma once

#include <string>

namespace skysep {

// `v` as a JSON string literal: quotes and backslashes escaped, control characters as \uXXXX.
std::string JsonString(const std::string& v);

}  // namespace skysep
