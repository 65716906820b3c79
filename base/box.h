// Axis-aligned boxes.
#pragma once

#include <algorithm>
#include <limits>

#include <glm/glm.hpp>

namespace aof {

struct Box {
  glm::dvec3 min{std::numeric_limits<double>::infinity()};
  glm::dvec3 max{-std::numeric_limits<double>::infinity()};

  bool empty() const { return !(min.x <= max.x && min.y <= max.y && min.z <= max.z); }
  glm::dvec3 size() const { return empty() ? glm::dvec3(0) : max - min; }
  glm::dvec3 center() const { return 0.5 * (min + max); }
  void extend(const glm::dvec3& p) {
    min = glm::min(min, p);
    max = glm::max(max, p);
  }
  void extend(const Box& b) {
    if (b.empty()) return;
    extend(b.min);
    extend(b.max);
  }
  bool contains(const glm::dvec3& p) const {
    return p.x >= min.x && p.y >= min.y && p.z >= min.z && p.x <= max.x && p.y <= max.y &&
           p.z <= max.z;
  }
  Box expanded(double margin) const { return {min - glm::dvec3(margin), max + glm::dvec3(margin)}; }
  Box transformed(const glm::dmat4& m) const {
    Box out;
    if (empty()) return out;
    for (int i = 0; i < 8; ++i) {
      glm::dvec3 c{(i & 1) ? max.x : min.x, (i & 2) ? max.y : min.y, (i & 4) ? max.z : min.z};
      out.extend(glm::dvec3(m * glm::dvec4(c, 1.0)));
    }
    return out;
  }
};

}  // namespace aof
