#include "server/listen_address.h"

#include <arpa/inet.h>

#include <charconv>
#include <cstring>

#include "base/error.h"

namespace aof::server {
namespace {

bool isLoopback(const std::string& host, bool& valid) {
  in_addr v4{};
  in6_addr v6{};
  valid = true;
  if (::inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  if (::inet_pton(AF_INET6, host.c_str(), &v6) == 1) {
    if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
  }
  valid = false;
  return false;
}

}  // namespace

std::string ListenAddress::url(int boundPort) const {
  const bool v6 = host.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + host + "]" : host) + ":" + std::to_string(boundPort);
}

ListenAddress parseListenAddress(const std::string& text) {
  const std::string usage =
      "--listen '" + text +
      "': expected HOST:PORT with a numeric address (127.0.0.1:8765, [::1]:8765)";
  std::string host, port;
  if (!text.empty() && text[0] == '[') {
    const size_t close = text.find(']');
    if (close == std::string::npos || close + 1 >= text.size() || text[close + 1] != ':')
      throw Error(usage);
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else {
    const size_t colon = text.rfind(':');
    if (colon == std::string::npos || text.find(':') != colon) throw Error(usage);
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
  }
  ListenAddress a;
  a.host = host == "localhost" ? "127.0.0.1" : host;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), a.port);
  if (ec != std::errc() || end != port.data() + port.size() || a.port < 0 || a.port > 65535)
    throw Error(usage);
  bool valid = false;
  a.loopback = isLoopback(a.host, valid);
  if (!valid) throw Error(usage);
  return a;
}

}  // namespace aof::server
