#include "raytrace/ray_scene.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>

#include "base/error.h"

namespace aof::raytrace {
namespace {

std::string errorName(RTCError e) {
  switch (e) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "error " + std::to_string(static_cast<int>(e));
}

void check(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE) throw Error(std::string("Embree: ") + what + ": " + errorName(e));
}

// A context filter that keeps front faces only (hits whose normal faces the ray).
void frontFacesOnly(const RTCFilterFunctionNArguments* args) {
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    const float facing =
        RTCHitN_Ng_x(args->hit, args->N, i) * RTCRayN_dir_x(args->ray, args->N, i) +
        RTCHitN_Ng_y(args->hit, args->N, i) * RTCRayN_dir_y(args->ray, args->N, i) +
        RTCHitN_Ng_z(args->hit, args->N, i) * RTCRayN_dir_z(args->ray, args->N, i);
    if (facing > 0.0f) args->valid[i] = 0;
  }
}

struct GeometryRelease {
  void operator()(RTCGeometry g) const { rtcReleaseGeometry(g); }
};

}  // namespace

RayScene::RayScene(const TriangleMesh& mesh) {
  device_.reset(rtcNewDevice(nullptr));
  if (!device_)
    throw Error("Embree: cannot create a device: " + errorName(rtcGetDeviceError(nullptr)));
  RTCDevice device = device_.get();
  scene_.reset(rtcNewScene(device));
  check(device, "cannot create a scene");
  // Context filters run only for queries that set one (nearest's front-face tie).
  rtcSetSceneFlags(scene_.get(), RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  rtcSetSceneBuildQuality(scene_.get(), RTC_BUILD_QUALITY_HIGH);

  if (!mesh.empty()) {
    for (uint32_t i : mesh.indices)
      if (i >= mesh.positions.size()) throw Error("Embree: a triangle index is out of range");
    std::unique_ptr<RTCGeometryTy, GeometryRelease> geometry(
        rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE));
    check(device, "cannot create a triangle geometry");
    auto* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                3 * sizeof(float), mesh.positions.size()));
    auto* indices = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), mesh.triangleCount()));
    check(device, "cannot allocate the geometry buffers");
    static_assert(sizeof(glm::vec3) == 3 * sizeof(float));
    std::memcpy(vertices, mesh.positions.data(), mesh.positions.size() * sizeof(glm::vec3));
    std::memcpy(indices, mesh.indices.data(), mesh.triangleCount() * 3 * sizeof(unsigned));
    rtcCommitGeometry(geometry.get());
    rtcAttachGeometry(scene_.get(), geometry.get());  // the scene keeps its own reference
    check(device, "cannot attach the triangles");
  }
  rtcCommitScene(scene_.get());
  check(device, "cannot build the scene");
}

bool RayScene::occluded(const glm::vec3& origin, const glm::vec3& direction, float tnear,
                        float tfar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  RTCRay ray;
  ray.org_x = origin.x;
  ray.org_y = origin.y;
  ray.org_z = origin.z;
  ray.tnear = tnear;
  ray.dir_x = direction.x;
  ray.dir_y = direction.y;
  ray.dir_z = direction.z;
  ray.time = 0.0f;
  ray.tfar = tfar;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(scene_.get(), &context, &ray);
  return ray.tfar == -std::numeric_limits<float>::infinity();  // Embree's mark for "hit"
}

RayScene::Hit RayScene::nearest(const glm::vec3& origin, const glm::vec3& direction, float tnear,
                                float tfar, float frontTie) const {
  auto cast = [&](float from, float to, RTCFilterFunctionN filter) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.filter = filter;
    RTCRayHit rh;
    rh.ray.org_x = origin.x;
    rh.ray.org_y = origin.y;
    rh.ray.org_z = origin.z;
    rh.ray.tnear = from;
    rh.ray.dir_x = direction.x;
    rh.ray.dir_y = direction.y;
    rh.ray.dir_z = direction.z;
    rh.ray.time = 0.0f;
    rh.ray.tfar = to;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_.get(), &context, &rh);
    return rh;
  };
  const RTCRayHit rh = cast(tnear, tfar, nullptr);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return Hit::None;
  // Embree's Ng = (v1 - v0) x (v2 - v0): the counter-clockwise (outward) normal.
  const float facing =
      rh.hit.Ng_x * direction.x + rh.hit.Ng_y * direction.y + rh.hit.Ng_z * direction.z;
  if (facing <= 0.0f) return Hit::FrontFace;
  if (frontTie > 0.0f) {
    const float t = rh.ray.tfar;  // the back face's distance
    const RTCRayHit tie =
        cast(std::max(tnear, t * (1.0f - frontTie)), t * (1.0f + frontTie), frontFacesOnly);
    if (tie.hit.geomID != RTC_INVALID_GEOMETRY_ID) return Hit::FrontFace;
  }
  return Hit::BackFace;
}

}  // namespace aof::raytrace
