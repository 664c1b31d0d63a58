// The monitor's web server (`skysep monitor --http`): one page, pushed live by polling twice a
// second, its JSON API and Prometheus' /metrics, all from a MonitorState the monitor command
// feeds. Every asset is in the binary: the page works with no internet. docs/monitoring.md lists
// what it exposes.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "monitor/http_options.h"
#include "monitor/run_state.h"

namespace httplib {
class Server;
}

namespace skysep::monitor {

// The page polls twice a second. Routes: "/" the page; "/api/runs"; "/api/run?id=RUN&since=N" (the
// episodes after N);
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
