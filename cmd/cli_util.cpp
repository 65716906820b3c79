#include "cmd/cli_util.h"

#include <sstream>

#include "base/error.h"

namespace aof::cmd {

glm::ivec3 parseIntTriple(const std::string& text, const std::string& flag) {
  glm::ivec3 v;
  std::string rest = text;
  for (char& c : rest)
    if (c == 'x' || c == 'X') c = ',';
  std::stringstream ss(rest);
  std::string part;
  int i = 0;
  while (std::getline(ss, part, ',')) {
    if (i >= 3) throw Error(flag + " '" + text + "': expected three integers X,Y,Z");
    size_t used = 0;
    try {
      v[i] = std::stoi(part, &used);
    } catch (const std::exception&) {
      throw Error(flag + " '" + text + "': expected three integers X,Y,Z");
    }
    if (used != part.size()) throw Error(flag + " '" + text + "': expected three integers X,Y,Z");
    ++i;
  }
  if (i != 3) throw Error(flag + " '" + text + "': expected three integers X,Y,Z");
  return v;
}

}  // namespace aof::cmd
