// The monitor's web server (`skysep monitor --http`): one page, pushed live by polling twice a
// second, its JSON API and Prometheus' /metrics, all from a MonitorState the monitor command
// feeds. Every asset is in the binary: the page works with no internet. docs/monitoring.md lists
// what it exposes.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "monitor/run_state.h"

namespace httplib {
class Server;
}

namespace skysep::monitor {

struct DashboardOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port (port() says which)
  // Required of every request when not empty: "Authorization: Bearer TOKEN" or "?token=TOKEN".
  std::string token;
};

// "HOST:PORT" (HOST a dotted IPv4 address or "localhost"; PORT 0-65535). Throws
// Error(kInvalidArgument) naming the flag and the value.
DashboardOptions ParseHttpAddress(const std::string& flag, const std::string& value);
// 127.0.0.0/8 or "localhost".
bool IsLoopback(const std::string& host);

// The page polls twice a second. Routes: "/" the page; "/api/runs"; "/api/run?id=RUN&since=N" (the episodes after N);
// "/api/airspace?id=RUN"; "/metrics". Anything else is 404; a run id that is not one of the
// watched runs 404 with a JSON error; a malformed parameter 400; a missing or wrong token 401.
class Dashboard {
 public:
  // `state` and `mu` are not owned; every read of `state` holds `mu`.
  Dashboard(const MonitorState* state, std::mutex* mu, DashboardOptions options);
  ~Dashboard();
  Dashboard(const Dashboard&) = delete;
  Dashboard& operator=(const Dashboard&) = delete;

  // Binds and serves on a thread of its own. Throws Error(kUnavailable) naming the address
  // when it cannot bind.
  void Start();
  void Stop();
  int port() const { return port_; }
  const std::string& host() const { return options_.host; }

 private:
  const MonitorState* state_;
  std::mutex* mu_;
  DashboardOptions options_;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_ = 0;
};

}  // namespace skysep::monitor
