#include "monitor/dashboard.h"

#include <sys/socket.h>

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <thread>

#include <fmt/format.h>
#include <httplib.h>

#include "common/config.h"
#include "common/error.h"
#include "common/json.h"
#include "common/log.h"
#include "monitor/dashboard_html.h"

namespace skysep::monitor {

namespace {

// The same length and bytes, in time independent of where they differ.
bool SameToken(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char d = 0;
  for (size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ b[i]);
  return d == 0;
}

bool IPv4Literal(const std::string& h) {
  int parts = 0;
  size_t at = 0;
  while (at <= h.size()) {
    const size_t dot = std::min(h.find('.', at), h.size());
    const std::string part = h.substr(at, dot - at);
    if (part.empty() || part.size() > 3 ||
        part.find_first_not_of("0123456789") != std::string::npos)
      return false;
    ++parts;
    at = dot + 1;
  }
  return parts == 4;
}

// The Host a browser sent names this dashboard: a loopback name, its own address, or (bound to
// every address) an address literal. A DNS name of someone else's (DNS rebinding: a page of
// theirs that resolves to this machine) is refused.
bool HostAllowed(const std::string& header, const std::string& bound) {
  std::string name = header;
  if (!name.empty() && name.front() == '[') return name.substr(0, name.find(']') + 1) == "[::1]";
  const size_t colon = name.rfind(':');
  if (colon != std::string::npos) name.resize(colon);
  if (name == "localhost" || name == bound) return true;
  if (!IPv4Literal(name)) return false;
  return name.rfind("127.", 0) == 0 || bound == "0.0.0.0";
}

void JsonError(httplib::Response& res, int status, const std::string& why) {
  res.status = status;
  res.set_content(fmt::format("{{\"error\":{}}}", JsonString(why)), "application/json");
}

}  // namespace

Dashboard::Dashboard(const MonitorState* state, std::mutex* mu, DashboardOptions options)
    : state_(state),
      mu_(mu),
      options_(std::move(options)),
      server_(std::make_unique<httplib::Server>()) {
  httplib::Server& s = *server_;
  // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, with which a second monitor on the
  // same port would silently share its requests.
  s.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  s.set_payload_max_length(64 << 10);
  // Slow clients cannot starve the others: a request whose next byte takes over a second is
  // dropped (a browser sends it at once), 32 workers, and a backlog of 128
  // (CPPHTTPLIB_LISTEN_BACKLOG, monitor/CMakeLists.txt) instead of httplib's 5.
  s.new_task_queue = [] { return new httplib::ThreadPool(32); };
  s.set_read_timeout(1, 0);
  s.set_write_timeout(5, 0);
  s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    if (!HostAllowed(req.get_header_value("Host"), options_.host)) {
      res.status = 421;
      res.set_content(
          "421: this dashboard answers only to its own address (Host: localhost, 127.0.0.1 or "
          "the --http address)\n",
          "text/plain");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (options_.token.empty()) return httplib::Server::HandlerResponse::Unhandled;
    std::string given = req.get_param_value("token");
    const std::string auth = req.get_header_value("Authorization");
    if (auth.rfind("Bearer ", 0) == 0) given = auth.substr(7);
    if (SameToken(given, options_.token)) return httplib::Server::HandlerResponse::Unhandled;
    res.status = 401;
    res.set_header("WWW-Authenticate", "Bearer");
    res.set_content(
        "401: this dashboard needs its token (Authorization: Bearer TOKEN, or "
        "?token=TOKEN)\n",
        "text/plain");
    return httplib::Server::HandlerResponse::Handled;
  });
  s.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(kDashboardHtml, "text/html; charset=utf-8");
  });
  s.Get("/api/runs", [this](const httplib::Request&, httplib::Response& res) {
    std::lock_guard<std::mutex> lock(*mu_);
    res.set_content(state_->RunsJson(), "application/json");
  });
  s.Get("/api/run", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.get_param_value("id");
    if (!ValidRunId(id))
      return JsonError(res, 400, std::string("id: must be a run id (") + kRunIdRule + ")");
    int64_t since = 0;
    if (req.has_param("since")) {
      const std::string v = req.get_param_value("since");
      const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), since);
      if (ec != std::errc() || end != v.data() + v.size() || since < 0) {
        return JsonError(res, 400, "since: must be a whole number >= 0");
      }
    }
    std::lock_guard<std::mutex> lock(*mu_);
    const std::string body = state_->RunJson(id, state_->SecondsAt(Clock::now()), since);
    if (body.empty()) return JsonError(res, 404, "no run '" + id + "' on this monitor's domain");
    res.set_content(body, "application/json");
  });
  s.Get("/api/airspace", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.get_param_value("id");
    if (!ValidRunId(id))
      return JsonError(res, 400, std::string("id: must be a run id (") + kRunIdRule + ")");
    std::lock_guard<std::mutex> lock(*mu_);
    const std::string body = state_->AirspaceJson(id);
    if (body.empty()) return JsonError(res, 404, "no airspace published for run '" + id + "' yet");
    res.set_content(body, "application/json");
  });
  s.Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
    std::lock_guard<std::mutex> lock(*mu_);
    res.set_content(state_->PrometheusText(state_->SecondsAt(Clock::now())),
                    "text/plain; version=0.0.4; charset=utf-8");
  });
  s.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (res.status == 404 && res.body.empty()) {
      res.set_content(
          "404: nothing at this path (the dashboard serves /, /api/runs, /api/run, "
          "/api/airspace and /metrics)\n",
          "text/plain");
    }
    (void)req;
  });
  s.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
    res.status = 500;
    res.set_content("500: the monitor could not answer this request\n", "text/plain");
  });
}

Dashboard::~Dashboard() { Stop(); }

void Dashboard::Start() {
  if (options_.port == 0) {
    port_ = server_->bind_to_any_port(options_.host);
  } else {
    port_ = server_->bind_to_port(options_.host, options_.port) ? options_.port : -1;
  }
  if (port_ <= 0) {
    throw Error(ErrorCode::kUnavailable,
                fmt::format("--http {}:{}: cannot listen there (in use, or not this machine's "
                            "address)",
                            options_.host, options_.port));
  }
  thread_ = std::thread([this] { server_->listen_after_bind(); });
  // A stop before the loop runs would be missed (and the join would wait forever).
  for (int i = 0; i < 5000 && !server_->is_running(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

void Dashboard::Stop() {
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace skysep::monitor
