// The `skysep` program: one CLI11 app with a subcommand per job.
#pragma once

namespace skysep::cli {

// Parses the command line and runs the chosen subcommand; returns the process exit status.
// Errors are logged and mapped to exit codes (2 usage, 3 not built yet, 1 other).
int Main(int argc, char** argv);

}  // namespace skysep::cli
