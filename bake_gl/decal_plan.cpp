#include "bake_gl/decal_plan.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

#include "base/error.h"

namespace aof::bake {
namespace {

std::string describe(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// The highest upward-facing surface of `ground` at (x, z), no higher than `ceiling`.
std::optional<double> surfaceBelow(const TriangleMesh& ground, double x, double z, double ceiling) {
  std::optional<double> best;
  for (size_t t = 0; t + 2 < ground.indices.size(); t += 3) {
    const glm::dvec3 a(ground.positions[ground.indices[t]]),
        b(ground.positions[ground.indices[t + 1]]), c(ground.positions[ground.indices[t + 2]]);
    const glm::dvec3 n = glm::cross(b - a, c - a);
    const double len = glm::length(n);
    if (!(len > 0.0) || n.y < 0.7 * len) continue;  // not an upward-facing floor
    // Barycentric coordinates of (x, z) in the triangle's XZ projection (n.y > 0: CCW seen from
    // above).
    const double d = (b.x - a.x) * (c.z - a.z) - (c.x - a.x) * (b.z - a.z);
    if (d == 0.0) continue;
    const double l1 = ((x - a.x) * (c.z - a.z) - (c.x - a.x) * (z - a.z)) / d;
    const double l2 = ((b.x - a.x) * (z - a.z) - (x - a.x) * (b.z - a.z)) / d;
    if (l1 < 0.0 || l2 < 0.0 || l1 + l2 > 1.0) continue;
    const double y = a.y + l1 * (b.y - a.y) + l2 * (c.y - a.y);
    if (y <= ceiling && (!best || y > *best)) best = y;
  }
  return best;
}

}  // namespace

glm::dvec4 autoDecalPlane(const Scene& scene, int node, const TriangleMesh& world, double tolerance,
                          AutoPlaneGround* found) {
  const Box b = world.bounds();
  // The rest of the default scene: what the object can rest on.
  TriangleMesh ground;
  for (size_t i = 0; i < scene.nodes().size(); ++i) {
    const Node& n = scene.nodes()[i];
    if (!n.inScene || n.mesh < 0 || scene.isInSubtree(static_cast<int>(i), node)) continue;
    const TriangleMesh& mesh = scene.meshes()[n.mesh].geometry;
    const Box local = mesh.bounds();
    const glm::dmat4 once(1.0);
    const std::span<const glm::dmat4> copies =
        n.instances ? std::span<const glm::dmat4>(*n.instances) : std::span(&once, 1);
    for (const glm::dmat4& instance : copies) {
      const glm::dmat4 m = n.world * instance;
      const Box nb = local.transformed(m);
      if (nb.max.x < b.min.x || nb.min.x > b.max.x || nb.max.z < b.min.z || nb.min.z > b.max.z)
        continue;
      ground.append(mesh, m);
    }
  }
  // Probe the footprint's centre and eight points towards its corners and sides.
  std::optional<double> level, lowest;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) {
      const double x = b.center().x + 0.4 * i * b.size().x, z = b.center().z + 0.4 * j * b.size().z;
      if (auto y = surfaceBelow(ground, x, z, b.min.y + tolerance)) {
        level = std::max(level.value_or(*y), *y);
        lowest = std::min(lowest.value_or(*y), *y);
      }
    }
  const bool grounded = level && *level >= b.min.y - tolerance;
  if (found) *found = {grounded, grounded ? *level - *lowest : 0.0};
  const double y = grounded ? *level : b.min.y;
  return {0.0, 1.0, 0.0, -y};
}

DecalPlan planDecal(const Scene& scene, int node, const DecalOverrides& overrides) {
  const Node& n = scene.nodes()[node];
  const std::string where = scene.displayName() + ": node '" + n.name + "' (aodecal)";
  const DecalSpec spec = n.decal.value_or(DecalSpec{});
  DecalPlan p;
  p.node = node;
  p.name = n.name;
  p.objectGeometry = scene.objectGeometry(node);
  if (p.objectGeometry.empty()) throw Error(where + " has no triangle geometry to bake");
  if (!isInvertible(n.world))
    throw Error(where + ": its world transform is singular (a zero scale, or axes that coincide)");
  p.worldGeometry.append(p.objectGeometry, n.world);
  p.geometryHash = geometryHash(p.objectGeometry);
  const Box wb = p.worldGeometry.bounds();
  const double extent = std::max({wb.size().x, wb.size().y, wb.size().z});
  if (!(extent > 0.0) || !std::isfinite(extent))
    throw Error(where + ": its geometry has no extent");

  if (!spec.height)
    throw Error(where + ": height is required (the thickness above the plane the decal covers)");
  p.height = *spec.height;
  if (!(p.height > 0.0) || !std::isfinite(p.height))
    throw Error(where + ": height " + describe(p.height) + " must be a positive number");
  // Layer heights below float precision at the object's scale would be placed by rounding.
  // (The slack: the extent comes from float positions, 1.6f a hair above 1.6.)
  if (p.height < 1e-4 * extent * (1.0 - 1e-6))
    throw Error(where + ": height " + describe(p.height) + " is too small for the object's size " +
                describe(extent) + " (at least 1e-4 of it)");
  const double touch = 0.1 * p.height;  // how far above the plane the object's lowest point may be

  if (spec.plane) {
    const glm::dvec4 plane = *spec.plane;
    for (int k = 0; k < 4; ++k)
      if (!std::isfinite(plane[k])) throw Error(where + ": the plane holds a non-finite number");
    // Scaled by its largest component first, so that [1e300, 0, 0, d] does not overflow.
    const double largest = std::max({std::abs(plane.x), std::abs(plane.y), std::abs(plane.z)});
    if (!(largest > 0.0)) throw Error(where + ": the plane's normal [nx, ny, nz] is zero");
    const glm::dvec3 normal = glm::dvec3(plane) / largest;
    p.plane = glm::dvec4(normal / glm::length(normal), plane.w / largest / glm::length(normal));
    if (!std::isfinite(p.plane.w))
      throw Error(where + ": the plane's d is too large for its normal");
  } else {
    p.autoPlane = true;
    AutoPlaneGround ground;
    p.plane = autoDecalPlane(scene, node, p.worldGeometry, touch, &ground);
    if (ground.found && ground.spread > touch)
      p.warnings.push_back("node '" + n.name +
                           "' (aodecal, plane auto): the ground under it is not level (its "
                           "heights spread " +
                           describe(ground.spread) +
                           "); the plane is horizontal at the highest (set extras.aodecal.plane "
                           "for a slope)");
    if (!ground.found)
      p.warnings.push_back(
          "node '" + n.name +
          "' (aodecal, plane auto): no upward-facing surface of the scene lies under it within "
          "0.1 x height of its lowest point; the plane is at its lowest point (set "
          "extras.aodecal.plane if it rests on something else)");
  }
  const glm::dvec3 N(p.plane);
  double lowest = std::numeric_limits<double>::infinity(), highest = -lowest;
  for (const glm::vec3& v : p.worldGeometry.positions) {
    const double dist = glm::dot(N, glm::dvec3(v)) + p.plane.w;
    lowest = std::min(lowest, dist);
    highest = std::max(highest, dist);
  }
  // Rising less than 1e-6 of its size above the plane is lying in it: float positions and
  // renders cannot tell such a sheet from the plane (the height field put the plane's layer
  // under it, fully occluded, where a G-buffer shows the plane through it).
  const double flat = 1e-6 * extent;
  if (!(highest > flat) && highest >= -touch && lowest >= -touch)
    throw Error(where +
                ": the object lies flat in its plane (nothing of it rises more than 1e-6 of "
                "its size above the plane to occlude)");
  if (!(highest > flat))
    throw Error(
        where +
        ": the object lies behind its plane (the plane's normal must point towards the object)");
  if (lowest > touch)
    throw Error(where + ": the object does not touch its plane (its lowest point is " +
                describe(lowest) + " above it; at most 0.1 * height = " + describe(touch) + ")");

  // Tangent axes: the node's own x axis laid onto the plane (so a rotated object gets a
  // tight rectangle), or its z axis when x stands on the plane.
  const glm::dmat3 basis(n.world);
  glm::dvec3 T = basis[0] - glm::dot(basis[0], N) * N;
  if (glm::length(T) < 1e-6 * glm::length(basis[0])) T = basis[2] - glm::dot(basis[2], N) * N;
  if (glm::length(T) < 1e-12)
    T = std::abs(N.x) < 0.9 ? glm::cross(N, glm::dvec3(1, 0, 0))
                            : glm::cross(N, glm::dvec3(0, 1, 0));
  T = glm::normalize(T);
  const glm::dvec3 V = glm::cross(T, N);
  double s0 = std::numeric_limits<double>::infinity(), s1 = -s0, t0 = s0, t1 = -s0;
  for (const glm::vec3& v : p.worldGeometry.positions) {
    const double s = glm::dot(T, glm::dvec3(v)), t = glm::dot(V, glm::dvec3(v));
    s0 = std::min(s0, s), s1 = std::max(s1, s), t0 = std::min(t0, t), t1 = std::max(t1, t);
  }
  const double footprint = std::max(s1 - s0, t1 - t0);
  p.margin = spec.padding.value_or(std::max(p.height, 0.25 * footprint));
  if (!(p.margin >= 0.0) || !std::isfinite(p.margin))
    throw Error(where + ": padding must be a non-negative number");
  s0 -= p.margin, s1 += p.margin, t0 -= p.margin, t1 += p.margin;
  if (!(s1 - s0 > 0.0) || !(t1 - t0 > 0.0))
    throw Error(where + ": the object has no footprint on its plane");

  if (overrides.res) {
    p.res = *overrides.res;
  } else if (spec.res) {
    p.res = *spec.res;
  } else {
    // Longest side 128 texels, the other 64..128 by the footprint's aspect.
    const double aspect = (t1 - t0) / (s1 - s0);
    const auto side = [](double f) {
      return std::clamp(static_cast<int>(std::lround(kDefaultDecalLongestRes * f)),
                        kDefaultDecalShortestRes, kDefaultDecalLongestRes);
    };
    p.res = aspect <= 1.0 ? glm::ivec2(kDefaultDecalLongestRes, side(aspect))
                          : glm::ivec2(side(1.0 / aspect), kDefaultDecalLongestRes);
  }
  for (int c = 0; c < 2; ++c)
    if (p.res[c] < kMinDecalRes || p.res[c] > kMaxDecalRes)
      throw Error(where + ": res " + std::to_string(p.res[c]) + " on the " + (c ? "v" : "u") +
                  " axis is out of range " + std::to_string(kMinDecalRes) + ".." +
                  std::to_string(kMaxDecalRes));
  if (overrides.resScale != 1.0)
    for (int c = 0; c < 2; ++c)
      p.res[c] = std::clamp(static_cast<int>(std::lround(p.res[c] * overrides.resScale)),
                            kMinDecalRes, kMaxDecalRes);

  // The plane point under the rectangle's (s0, t0) corner.
  const glm::dvec3 onPlane = -p.plane.w * N;
  p.worldFrame.origin = onPlane + (s0 - glm::dot(T, onPlane)) * T + (t0 - glm::dot(V, onPlane)) * V;
  p.worldFrame.u = (s1 - s0) * T;
  p.worldFrame.v = (t1 - t0) * V;
  p.worldFrame.n = p.height * N;
  const glm::dmat4 objectFromWorld = glm::inverse(n.world);
  const glm::dmat3 linear(objectFromWorld);
  p.objectFrame.origin = glm::dvec3(objectFromWorld * glm::dvec4(p.worldFrame.origin, 1.0));
  p.objectFrame.u = linear * p.worldFrame.u;
  p.objectFrame.v = linear * p.worldFrame.v;
  p.objectFrame.n = linear * p.worldFrame.n;
  return p;
}

}  // namespace aof::bake
