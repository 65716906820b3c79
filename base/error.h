// The one exception type the tools report to users: a one-line message that names the
// file (or flag) and what is wrong with it.
#pragma once

#include <stdexcept>
#include <string>

namespace aof {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace aof
