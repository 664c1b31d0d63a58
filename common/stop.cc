#include "common/stop.h"

#include <csignal>
#include <cstdlib>

namespace skysep::stop {
namespace {

std::atomic<bool> g_requested{false};
std::atomic<int> g_signals{0};
std::atomic<bool> g_supervise{false};

extern "C" void OnStopSignal(int) {
  if (g_signals.fetch_add(1) > 0 && !g_supervise.load()) std::_Exit(130);
  g_requested = true;
}
extern "C" void OnHangup(int) { g_requested = true; }

}  // namespace

void InstallHandlers(bool supervise) {
  g_supervise = supervise;
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
  std::signal(SIGHUP, OnHangup);
}

bool Requested() { return g_requested.load(); }
void Request() { g_requested = true; }
int Signals() { return g_signals.load(); }
const std::atomic<bool>* Flag() { return &g_requested; }

}  // namespace skysep::stop
