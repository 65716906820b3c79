// What a client asks the server to bake: a scene (a path under --root, or an uploaded GLB)
// and the options of `aofield bake`.  Parsing is strict: a wrong type, an out-of-range value
// or an unknown field is a RequestError 400 that names the field.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "bake_gl/bake_scene.h"

namespace aof::server {

struct BakeRequest {
  std::string scene;  // JSON form only: the path under --root
  std::string name;   // upload form only: how the job names its scene (default "upload.glb")
  std::vector<std::string> objects;
  std::optional<glm::ivec3> res;
  std::optional<int> cube;
  std::optional<double> padding;
  Boundary boundary = bake::BakeOptions{}.boundary;
  bake::Method method = bake::BakeOptions{}.method;
  double lodError = bake::BakeOptions{}.lodErrorTexels;  // raster: --lod-error, in texels

  // The options as JSON (the API's field names), for the journal and job descriptions.
  nlohmann::json optionsJson() const;
  bake::BakeOptions bakeOptions(gl::Backend backend) const;
};

// POST /v1/bakes with a JSON body; "scene" is required.
BakeRequest parseJsonRequest(std::string_view body);
// POST /v1/bakes with a GLB body: the options come from the query string.
BakeRequest parseUploadQuery(const std::multimap<std::string, std::string>& query);
// The journal's copy of a request's options (as written by optionsJson).
BakeRequest requestFromOptions(const nlohmann::json& options);

}  // namespace aof::server
