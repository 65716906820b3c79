#include "base/camera.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "base/error.h"
#include "base/scene.h"

namespace aof {

glm::dvec3 Camera::cameraRay(double x, double y) const {
  const double t = std::tan(0.5 * yfov);
  const double ndcX = 2.0 * (x + 0.5) / width - 1.0;
  const double ndcY = 1.0 - 2.0 * (y + 0.5) / height;
  return {ndcX * t * aspect(), ndcY * t, -1.0};
}

glm::dvec3 Camera::worldPoint(int x, int y, double depth) const {
  return glm::dvec3(cameraToWorld * glm::dvec4(cameraRay(x, y) * depth, 1.0));
}

glm::dmat4 Camera::projection(double nearPlane, double farPlane) const {
  return glm::perspective(yfov, aspect(), nearPlane, farPlane);
}

namespace {

glm::dmat4 orthonormalised(const glm::dmat4& m) {
  glm::dvec3 back = glm::normalize(glm::dvec3(m[2]));
  glm::dvec3 right = glm::normalize(glm::cross(glm::dvec3(m[1]), back));
  glm::dvec3 up = glm::cross(back, right);
  glm::dmat4 out(1.0);
  out[0] = glm::dvec4(right, 0);
  out[1] = glm::dvec4(up, 0);
  out[2] = glm::dvec4(back, 0);
  out[3] = glm::dvec4(glm::dvec3(m[3]), 1);
  return out;
}

glm::dvec3 parseVec3(const std::string& text, const std::string& spec) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(part, &used));
      if (used != part.size()) throw std::invalid_argument(part);
    } catch (const std::exception&) {
      throw Error("--camera '" + spec + "': '" + text + "' is not three numbers");
    }
  }
  if (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
    throw Error("--camera '" + spec + "': '" + text + "' is not three finite numbers");
  return {v[0], v[1], v[2]};
}

}  // namespace

Camera resolveCamera(const Scene& scene, const std::string& spec, int width, int height) {
  Camera cam;
  cam.width = width;
  cam.height = height;
  if (spec.find('=') != std::string::npos) {
    std::optional<glm::dvec3> eye, target, up{glm::dvec3(0, 1, 0)};
    std::optional<double> fov;
    std::stringstream ss(spec);
    std::string item;
    while (std::getline(ss, item, ';')) {
      if (item.empty()) continue;
      const size_t eq = item.find('=');
      if (eq == std::string::npos)
        throw Error("--camera '" + spec + "': '" + item + "' is not key=value");
      const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
      if (key == "eye")
        eye = parseVec3(value, spec);
      else if (key == "target")
        target = parseVec3(value, spec);
      else if (key == "up")
        up = parseVec3(value, spec);
      else if (key == "fov") {
        try {
          fov = std::stod(value);
        } catch (const std::exception&) {
          throw Error("--camera '" + spec + "': fov '" + value + "' is not a number");
        }
      } else {
        throw Error("--camera '" + spec + "': unknown key '" + key +
                    "' (expected eye, target, up, fov)");
      }
    }
    if (!eye || !target || !fov)
      throw Error("--camera '" + spec + "': needs eye=, target= and fov=");
    if (!(*fov > 0.0 && *fov < 179.0))
      throw Error("--camera '" + spec + "': fov must be in (0, 179) degrees");
    const glm::dvec3 forward = *target - *eye;
    if (glm::length(forward) <= 0.0)
      throw Error("--camera '" + spec + "': eye and target coincide");
    if (!std::isfinite(glm::length(forward)))
      throw Error("--camera '" + spec +
                  "': eye and target are too far apart (their distance "
                  "overflows)");
    if (!(glm::length(*up) > 0.0)) throw Error("--camera '" + spec + "': up is the zero vector");
    if (!(glm::length(glm::cross(glm::normalize(forward), glm::normalize(*up))) >= 1e-9))
      throw Error("--camera '" + spec + "': up is parallel to the view direction");
    cam.cameraToWorld = glm::inverse(glm::lookAt(*eye, *target, *up));
    if (!isFinite(cam.cameraToWorld))
      throw Error("--camera '" + spec + "': eye, target and up give no finite camera");
    cam.yfov = *fov * std::numbers::pi / 180.0;
    return cam;
  }
  int index = -1;
  for (size_t i = 0; i < scene.cameras().size(); ++i)
    if (scene.cameras()[i].name == spec) index = static_cast<int>(i);
  if (index < 0 && !spec.empty() && spec.find_first_not_of("0123456789") == std::string::npos) {
    index = std::stoi(spec);
    if (index >= static_cast<int>(scene.cameras().size()))
      throw Error(scene.displayName() + ": camera index " + spec + " is out of range (" +
                  std::to_string(scene.cameras().size()) + " cameras)");
  }
  if (index < 0) throw Error(scene.displayName() + ": no camera named '" + spec + "'");
  const CameraDef& def = scene.cameras()[index];
  if (def.node < 0)
    throw Error(scene.displayName() + ": camera " + spec + " is not placed by any scene node");
  cam.cameraToWorld = orthonormalised(scene.nodes()[def.node].world);
  if (!isFinite(cam.cameraToWorld))
    throw Error(scene.displayName() + ": camera " + spec +
                ": its node's transform gives no view direction (a zero scale?)");
  cam.yfov = def.yfov;
  return cam;
}

glm::ivec2 parseImageSize(const std::string& text) {
  const size_t x = text.find_first_of("xX");
  int w = 0, h = 0;
  try {
    size_t used = 0;
    w = std::stoi(text.substr(0, x), &used);
    if (used != x) throw std::invalid_argument(text);
    const std::string rest = text.substr(x + 1);
    h = std::stoi(rest, &used);
    if (used != rest.size()) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    throw Error("--size '" + text + "': expected WxH, e.g. 1280x720");
  }
  if (x == std::string::npos || w < 1 || h < 1 || w > 16384 || h > 16384)
    throw Error("--size '" + text + "': width and height must be 1..16384");
  return {w, h};
}

}  // namespace aof
