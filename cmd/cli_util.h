// Parsing helpers shared by the subcommands.
#pragma once

#include <optional>
#include <string>

#include <glm/glm.hpp>

namespace aof::cmd {

// "X,Y,Z" -> ivec3; throws aof::Error naming the flag.
glm::ivec3 parseIntTriple(const std::string& text, const std::string& flag);
// "U,V" -> ivec2.
glm::ivec2 parseIntPair(const std::string& text, const std::string& flag);

}  // namespace aof::cmd
