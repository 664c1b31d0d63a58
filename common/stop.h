// The process's stop request, one facility for every command: the first SIGINT or SIGTERM sets
// it, a second exits at once with status 130 (unless the process supervises children: then it
// only counts, see Supervise), SIGHUP (the starting process died, or the terminal closed) sets
// it however often it comes, and code sets it (a stop message on the control topic). Loops poll
// Requested() between units of work.
#pragma once

#include <atomic>

namespace skysep::stop {

// Installs the handlers for SIGINT, SIGTERM and SIGHUP. With `supervise`, a second signal does
// not exit: the supervisor passes each signal on to its children and waits for them.
void InstallHandlers(bool supervise = false);
bool Requested();
void Request();
// SIGINT/SIGTERM received since the handlers were installed.
int Signals();
// The flag itself, for code that takes a `const std::atomic<bool>*`.
const std::atomic<bool>* Flag();

}  // namespace skysep::stop
