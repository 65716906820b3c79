// A request the server refuses: the HTTP status to answer with and a message for the client.
#pragma once

#include <string>

#include "base/error.h"

namespace aof::server {

// `text` with control bytes shown as '?', for quoting request data (a NUL included) in a
// message.
inline std::string printable(const std::string& text) {
  std::string shown;
  for (unsigned char c : text) shown += (c < 0x20 || c == 0x7f) ? '?' : static_cast<char>(c);
  return shown;
}

class RequestError : public Error {
 public:
  RequestError(int status, const std::string& message) : Error(message), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

}  // namespace aof::server
