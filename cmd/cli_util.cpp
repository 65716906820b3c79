#include "cmd/cli_util.h"

#include <sstream>

#include "base/error.h"

namespace aof::cmd {

namespace {

// "A,B[,C]" (or AxB): exactly n integers; throws aof::Error naming the flag.
template <int n>
glm::vec<n, int> parseInts(const std::string& text, const std::string& flag, const char* shape) {
  glm::vec<n, int> v;
  std::string rest = text;
  for (char& c : rest)
    if (c == 'x' || c == 'X') c = ',';
  std::stringstream ss(rest);
  std::string part;
  int i = 0;
  const Error bad(flag + " '" + text + "': expected " + shape);
  while (std::getline(ss, part, ',')) {
    if (i >= n) throw bad;
    size_t used = 0;
    try {
      v[i] = std::stoi(part, &used);
    } catch (const std::exception&) {
      throw bad;
    }
    if (used != part.size()) throw bad;
    ++i;
  }
  if (i != n) throw bad;
  return v;
}

}  // namespace

glm::ivec3 parseIntTriple(const std::string& text, const std::string& flag) {
  return parseInts<3>(text, flag, "three integers X,Y,Z");
}

glm::ivec2 parseIntPair(const std::string& text, const std::string& flag) {
  return parseInts<2>(text, flag, "two integers U,V");
}

}  // namespace aof::cmd
