#include "monitor/http_options.h"

#include <algorithm>
#include <regex>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep::monitor {

bool IsLoopback(const std::string& host) {
  return host == "localhost" || host.rfind("127.", 0) == 0;
}

DashboardOptions ParseHttpAddress(const std::string& flag, const std::string& value) {
  static const std::regex re(R"(^(localhost|\d{1,3}\.\d{1,3}\.\d{1,3}\.\d{1,3}):(\d{1,5})$)");
  std::smatch m;
  const auto bad = [&](const std::string& why) {
    return Error(ErrorCode::kInvalidArgument, fmt::format("{} = '{}': {}", flag, value, why));
  };
  if (!std::regex_match(value, m, re)) throw bad("must be HOST:PORT, e.g. 127.0.0.1:8080");
  DashboardOptions o;
  o.host = m[1].str();
  if (o.host != "localhost") {
    for (size_t at = 0; at < o.host.size();) {
      const size_t dot = std::min(o.host.find('.', at), o.host.size());
      if (std::stoi(o.host.substr(at, dot - at)) > 255)
        throw bad("an IPv4 address has parts 0-255");
      at = dot + 1;
    }
  }
  o.port = std::stoi(m[2].str());
  if (o.port > 65535) throw bad("the port must be in [0, 65535]");
  return o;
}

}  // namespace skysep::monitor
