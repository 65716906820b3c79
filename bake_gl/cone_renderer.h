// The interface every bake method implements: given voxel centres in the object's space,
// return what each voxel's cubemap sees of the object.
#pragma once

#include <memory>
#include <span>
#include <string_view>

#include <glm/glm.hpp>

#include "bake_gl/cone.h"

namespace aof::bake {

class ConeRenderer {
 public:
  virtual ~ConeRenderer() = default;
  virtual void render(std::span<const glm::dvec3> centres, std::span<ConeSums> out) = 0;
};

}  // namespace aof::bake
