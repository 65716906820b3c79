// Bearer tokens: the server compares the Authorization header with the token from
// --token-file in constant time; the client sends the same file's token.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace aof::server {

// The file's content without surrounding whitespace; throws aof::Error if it cannot be read,
// is empty, or holds more than one line.
std::string readTokenFile(const std::filesystem::path& path);

class TokenCheck {
 public:
  explicit TokenCheck(std::string_view token);
  // True for "Bearer <token>"; the time taken does not depend on how much of it matches.
  bool allows(std::string_view authorizationHeader) const;

 private:
  std::string
      digest_;  // SHA-256 of the token, so that both sides of the comparison have one length
};

}  // namespace aof::server
