// Ray queries against a triangle mesh through Embree: one device and one scene, built
// once (robust traversal, high build quality) and then only read, so any number of threads
// may query it at the same time.
#pragma once

#include <memory>

#include <embree3/rtcore.h>
#include <glm/glm.hpp>

#include "base/triangle_mesh.h"

namespace aof::raytrace {

class RayScene {
 public:
  // Throws aof::Error when Embree cannot create the device or build the scene.
  explicit RayScene(const TriangleMesh& mesh);

  // True when some triangle (front or back face) is hit at a distance in [tnear, tfar].
  bool occluded(const glm::vec3& origin, const glm::vec3& direction, float tnear, float tfar) const;

  enum class Hit { None, FrontFace, BackFace };
  // The nearest hit along the ray; a back face is one whose counter-clockwise normal points
  // along the ray (glTF winding: the ray left the inside of closed geometry).  Where the nearest
  // is a back face at distance t and a front face lies within t * frontTie behind it (two
  // coincident triangles of opposite winding: a double-sided sheet), the front face is taken.
  Hit nearest(const glm::vec3& origin, const glm::vec3& direction, float tnear, float tfar,
              float frontTie = 0.0f) const;

 private:
  struct DeviceRelease {
    void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
  };
  struct SceneRelease {
    void operator()(RTCScene s) const { rtcReleaseScene(s); }
  };
  // Declaration order matters: the scene is released before the device that owns it.
  std::unique_ptr<RTCDeviceTy, DeviceRelease> device_;
  std::unique_ptr<RTCSceneTy, SceneRelease> scene_;
};

}  // namespace aof::raytrace
