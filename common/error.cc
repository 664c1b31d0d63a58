#include "common/error.h"

#include <cstdio>
#include <cstdlib>

namespace skysep {

const char* ErrorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
      return "invalid argument";
    case ErrorCode::kParse:
      return "parse error";
    case ErrorCode::kNotFound:
      return "not found";
    case ErrorCode::kIo:
      return "I/O error";
    case ErrorCode::kCorrupt:
      return "corrupt data";
    case ErrorCode::kUnavailable:
      return "unavailable";
    case ErrorCode::kDiverged:
      return "diverged";
    case ErrorCode::kNotImplemented:
      return "not built yet";
    case ErrorCode::kInternal:
      return "internal error";
  }
  return "unknown error";
}

int ExitCode(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
    case ErrorCode::kParse:
      return 2;
    case ErrorCode::kNotImplemented:
      return 3;
    default:
      return 1;
  }
}

void CheckFailed(const char* expr, const char* file, int line, const std::string& msg) {
  std::fprintf(stderr, "skysep: check failed at %s:%d: %s: %s\n", file, line, expr, msg.c_str());
  std::abort();
}

}  // namespace skysep
