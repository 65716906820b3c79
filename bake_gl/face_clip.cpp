#include "bake_gl/face_clip.h"

#include "bake_gl/cubemap.h"

namespace aof::bake {

bool matchesCubeFaces(const std::array<FaceAxes, 6>& axes) {
  auto vectorOf = [](int axis, float sign) {
    glm::dvec3 v(0.0);
    v[axis] = sign;
    return v;
  };
  for (int f = 0; f < 6; ++f) {
    const CubeFace& face = cubeFaces()[f];
    const FaceAxes& a = axes[f];
    if (vectorOf(a.right, a.rightSign) != face.right || vectorOf(a.up, a.upSign) != face.up ||
        vectorOf(a.forward, a.forwardSign) != face.forward)
      return false;
  }
  return true;
}

}  // namespace aof::bake
