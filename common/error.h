// The project's one error policy.
//
// Recoverable failures (bad config, bad CLI input, I/O, corrupt files, transport failures) are
// thrown as skysep::Error, which carries a named code; callers branch on code(), never on the
// message. Exceptions from protobuf, DDS and LibTorch are turned into Error at the adapter that
// calls them. `main` catches Error, logs what() and exits with ExitCode(code()). Broken
// invariants are SKYSEP_CHECK failures, which abort with a message.
#pragma once

#include <stdexcept>
#include <string>

namespace skysep {

enum class ErrorCode {
  kInvalidArgument,  // a config value, CLI flag or parameter is out of its range
  kParse,            // a file or message could not be parsed
  kNotFound,         // a file or resource does not exist
  kIo,               // reading or writing failed
  kCorrupt,          // data failed a checksum or consistency check
  kUnavailable,      // a service or transport could not be reached or started
  kDiverged,         // training produced a non-finite loss, gradient or parameter
  kNotImplemented,   // the capability is not built yet
  kInternal,         // anything else
};

const char* ErrorCodeName(ErrorCode code);

// Process exit status for an error that reaches main: 2 for usage errors, 3 for not built,
// 1 otherwise.
int ExitCode(ErrorCode code);

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ErrorCode code() const { return code_; }

 private:
  ErrorCode code_;
};

[[noreturn]] void CheckFailed(const char* expr, const char* file, int line, const std::string& msg);

}  // namespace skysep

// Aborts with file, line and message when an invariant does not hold.
#define SKYSEP_CHECK(cond, msg)                                           \
  do {                                                                    \
    if (!(cond)) ::skysep::CheckFailed(#cond, __FILE__, __LINE__, (msg)); \
  } while (0)
