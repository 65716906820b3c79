#include "server/auth.h"

#include <cctype>
#include <fstream>
#include <sstream>

#include "base/error.h"
#include "base/hash.h"

namespace aof::server {
namespace {

std::string digestOf(std::string_view text) {
  Sha256 h;
  h.update(text);
  return h.hex();
}

bool constantTimeEqual(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace

std::string readTokenFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot read the token file");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string token = ss.str();
  const auto isSpace = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!token.empty() && isSpace(token.back())) token.pop_back();
  size_t start = 0;
  while (start < token.size() && isSpace(token[start])) ++start;
  token.erase(0, start);
  if (token.empty()) throw Error(path.string() + ": the token file is empty");
  for (char c : token)
    if (static_cast<unsigned char>(c) < 0x21 || static_cast<unsigned char>(c) > 0x7e)
      throw Error(path.string() + ": the token must be one word of printable ASCII");
  return token;
}

TokenCheck::TokenCheck(std::string_view token) : digest_(digestOf(token)) {}

bool TokenCheck::allows(std::string_view header) const {
  constexpr std::string_view kScheme = "Bearer ";
  if (header.size() <= kScheme.size()) return false;
  for (size_t i = 0; i < kScheme.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(header[i])) !=
        std::tolower(static_cast<unsigned char>(kScheme[i])))
      return false;
  return constantTimeEqual(digestOf(header.substr(kScheme.size())), digest_);
}

}  // namespace aof::server
