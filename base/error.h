// The one exception type the tools report to users: a one-line message that names the
// file (or flag) and what is wrong with it.
#pragma once

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace aof {

class Error : public std::runtime_error {
 public:
  // A NUL quoted from input (a file name from a URL, a glTF string) is shown as '?': what()
  // is a C string, and every reader of it would stop there.
  explicit Error(std::string message) : std::runtime_error(withoutNul(std::move(message))) {}

 private:
  static std::string withoutNul(std::string s) {
    std::replace(s.begin(), s.end(), '\0', '?');
    return s;
  }
};

}  // namespace aof
