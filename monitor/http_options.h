// Where the dashboard listens and what it requires (`monitor --http`, `--http-token`): parsed
// and checked in every build, the server itself only where libcpp-httplib-dev is (dashboard.h).
#pragma once

#include <string>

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

}  // namespace skysep::monitor
