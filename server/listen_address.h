// Where `aofield serve` listens.  Only numeric addresses (and "localhost") are accepted, so
// whether the server can be reached from other machines is never left to a name lookup.
#pragma once

#include <string>

namespace aof::server {

struct ListenAddress {
  std::string host;  // numeric IPv4 or IPv6, without brackets
  int port = 0;      // 0: the system picks one
  bool loopback = true;
  std::string url(int boundPort) const;  // "http://127.0.0.1:8765", "http://[::1]:8765"
};

// "HOST:PORT", "[IPV6]:PORT" or "localhost:PORT"; throws aof::Error naming --listen.
ListenAddress parseListenAddress(const std::string& text);

}  // namespace aof::server
