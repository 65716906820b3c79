// Pinhole cameras in glTF conventions: right-handed, the camera looks down its local -Z with
// +Y up; pixel (x, y) has y down, row 0 at the top, and its ray passes through the pixel
// centre.  Every command builds its rays and matrices here.
#pragma once

#include <string>

#include <glm/glm.hpp>

namespace aof {

class Scene;

struct Camera {
  glm::dmat4 cameraToWorld{1.0};  // orthonormal: columns right, up, back (+Z), eye
  double yfov = 0.8;              // vertical field of view, radians
  int width = 1280, height = 720;

  double aspect() const { return static_cast<double>(width) / height; }
  glm::dvec3 eye() const { return glm::dvec3(cameraToWorld[3]); }
  // Camera-space direction through the centre of pixel (x, y), with z = -1 (so that a point
  // at view depth t is t * cameraRay(x, y)).
  glm::dvec3 cameraRay(double x, double y) const;
  // World position of pixel (x, y) seen at view depth `depth` (distance along -Z).
  glm::dvec3 worldPoint(int x, int y, double depth) const;
  glm::dmat4 worldToCamera() const { return glm::inverse(cameraToWorld); }
  // OpenGL projection (clip z in [-w, w]) with row 0 of the image at the top after the usual
  // bottom-up framebuffer read is flipped.
  glm::dmat4 projection(double nearPlane, double farPlane) const;
};

// Parses --camera: a camera node name, a camera index, or
// "eye=X,Y,Z;target=X,Y,Z;up=X,Y,Z;fov=DEG".  Throws aof::Error naming what is wrong.
Camera resolveCamera(const Scene& scene, const std::string& spec, int width, int height);

// "WxH" -> (W, H); throws aof::Error.
glm::ivec2 parseImageSize(const std::string& text);

}  // namespace aof
