// A request the server refuses: the HTTP status to answer with and a message for the client.
#pragma once

#include <string>

#include "base/error.h"

namespace aof::server {

class RequestError : public Error {
 public:
  RequestError(int status, const std::string& message) : Error(message), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

}  // namespace aof::server
