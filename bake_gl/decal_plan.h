// Where a decal lies: the receiving plane (given, or found under the object), the rectangle
// on it that the texture covers, its resolution and height.  Everything here is checked, so
// the baker can trust it.
#pragma once

#include <optional>
#include <string>

#include <glm/glm.hpp>

#include "base/decal.h"
#include "base/scene.h"

namespace aof::bake {

inline constexpr int kDefaultDecalLongestRes = 128;
inline constexpr int kDefaultDecalShortestRes = 64;

struct DecalPlan {
  int node = -1;
  std::string name;
  std::string stem;             // NAME.aodecal, NAME.aodecal.exr
  TriangleMesh objectGeometry;  // the node's subtree in its own space (what the hash covers)
  TriangleMesh worldGeometry;   // the same in world space, where the decal is baked
  std::string geometryHash;
  glm::ivec2 res{0};
  double height = 0.0;  // world units above the plane the layers cover
  double margin = 0.0;  // world units around the object's footprint
  glm::dvec4 plane{0};  // world plane (unit normal, d): n.x + d = 0
  bool autoPlane = false;
  DecalFrame worldFrame;              // u, v span the rectangle, n = unit normal * height
  DecalFrame objectFrame;             // the same in the node's space (what the files store)
  std::vector<std::string> warnings;  // what the plan had to guess (to tell the user)
};

struct DecalOverrides {
  std::optional<glm::ivec2> res;  // --decal-res
  double resScale = 1.0;          // report sweeps
};

// Resolves a node's extras.aodecal; throws aof::Error naming the node for a decal that
// cannot be baked (no geometry, res out of range, height not positive, an object that does
// not touch its plane or lies behind it).
DecalPlan planDecal(const Scene& scene, int node, const DecalOverrides& overrides);

// The "auto" plane: the world's up axis (+Y), at the height of the highest upward-facing
// surface of the rest of the scene under the object's footprint that lies within
// `tolerance` above the object's lowest point (the ground it rests on or is sunk into), or
// at that lowest point when nothing is there.
// `ground`, when given, receives what was found under the footprint.
struct AutoPlaneGround {
  bool found = false;
  double spread = 0.0;  // the highest minus the lowest of the probes that met a surface
};
glm::dvec4 autoDecalPlane(const Scene& scene, int node, const TriangleMesh& world, double tolerance,
                          AutoPlaneGround* ground = nullptr);

}  // namespace aof::bake
