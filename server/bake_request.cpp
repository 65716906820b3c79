#include "server/bake_request.h"

#include <charconv>
#include <cmath>
#include <set>

#include "base/field.h"
#include "server/request_error.h"

namespace aof::server {
namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& message) {
  throw RequestError(400, message);
}

void checkRes(const glm::ivec3& r, const std::string& field) {
  for (int c = 0; c < 3; ++c)
    if (r[c] < 1 || r[c] > kMaxFieldRes)
      bad("'" + field + "': each of the three values must be in 1.." +
          std::to_string(kMaxFieldRes));
}

void checkCube(int cube, const std::string& field) {
  if (cube < bake::kMinCube || cube > bake::kMaxCube)
    bad("'" + field + "' must be in " + std::to_string(bake::kMinCube) + ".." +
        std::to_string(bake::kMaxCube));
}

void checkPadding(double p, const std::string& field) {
  if (!std::isfinite(p) || p < 0.0) bad("'" + field + "' must be a finite number >= 0");
}

void checkLodError(double e, const std::string& field) {
  static_assert(bake::kMaxLodErrorTexels == 8.0, "the message names the range");
  if (!(e >= 0.0 && e <= bake::kMaxLodErrorTexels))
    bad("'" + field + "' must be a number of texels in 0..8");
}

Boundary boundaryFrom(const std::string& s, const std::string& field) {
  auto b = parseBoundary(s);
  if (!b) bad("'" + field + "' must be one of fade, max, none");
  return *b;
}

bake::Method methodFrom(const std::string& s, const std::string& field) {
  auto m = bake::parseMethod(s);
  if (!m) bad("'" + field + "' must be one of " + bake::methodNames());
  return *m;
}

int integerField(const json& v, const std::string& field) {
  if (!v.is_number_integer()) bad("'" + field + "' must be an integer");
  const auto i = v.get<long long>();
  if (i < -1000000000LL || i > 1000000000LL) bad("'" + field + "' is out of range");
  return static_cast<int>(i);
}

std::string stringField(const json& v, const std::string& field) {
  if (!v.is_string()) bad("'" + field + "' must be a string");
  return v.get<std::string>();
}

void readOptions(const json& j, BakeRequest& r, bool sceneAllowed) {
  static const std::set<std::string> known = {"scene",   "objects",  "res",    "cube",
                                              "padding", "boundary", "method", "lod_error"};
  if (!j.is_object()) bad("the request body must be a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!known.count(it.key()) || (!sceneAllowed && it.key() == "scene"))
      bad("unknown field '" + it.key() +
          "' (known: scene, objects, res, cube, padding, boundary, method, lod_error)");
  if (auto it = j.find("scene"); it != j.end()) r.scene = stringField(*it, "scene");
  if (auto it = j.find("objects"); it != j.end()) {
    if (!it->is_array()) bad("'objects' must be an array of node names");
    for (const json& o : *it) {
      if (!o.is_string() || o.get<std::string>().empty())
        bad("'objects' must be an array of non-empty node names");
      r.objects.push_back(o.get<std::string>());
    }
  }
  if (auto it = j.find("res"); it != j.end()) {
    if (!it->is_array() || it->size() != 3) bad("'res' must be an array of three integers");
    glm::ivec3 v;
    for (int c = 0; c < 3; ++c) v[c] = integerField((*it)[c], "res");
    checkRes(v, "res");
    r.res = v;
  }
  if (auto it = j.find("cube"); it != j.end()) {
    r.cube = integerField(*it, "cube");
    checkCube(*r.cube, "cube");
  }
  if (auto it = j.find("padding"); it != j.end()) {
    if (!it->is_number()) bad("'padding' must be a number");
    r.padding = it->get<double>();
    checkPadding(*r.padding, "padding");
  }
  if (auto it = j.find("boundary"); it != j.end())
    r.boundary = boundaryFrom(stringField(*it, "boundary"), "boundary");
  if (auto it = j.find("method"); it != j.end())
    r.method = methodFrom(stringField(*it, "method"), "method");
  if (auto it = j.find("lod_error"); it != j.end()) {
    if (!it->is_number()) bad("'lod_error' must be a number");
    r.lodError = it->get<double>();
    checkLodError(r.lodError, "lod_error");
  }
}

int parseInt(const std::string& text, const std::string& field) {
  int v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size())
    bad("'" + field + "' must be an integer, not '" + text + "'");
  return v;
}

// Query values are percent-decoded bytes; the names a job keeps go into the journal's and the
// replies' JSON, which must be UTF-8.
bool isUtf8(const std::string& s) {
  try {
    (void)json(s).dump();
    return true;
  } catch (const json::type_error&) {
    return false;
  }
}

double parseNumber(const std::string& text, const std::string& field) {
  size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size())
    bad("'" + field + "' must be a number, not '" + text + "'");
  return v;
}

}  // namespace

json BakeRequest::optionsJson() const {
  json j = json::object();
  if (!objects.empty()) j["objects"] = objects;
  if (res) j["res"] = {res->x, res->y, res->z};
  if (cube) j["cube"] = *cube;
  if (padding) j["padding"] = *padding;
  j["boundary"] = std::string(toString(boundary));
  j["method"] = std::string(bake::toString(method));
  j["lod_error"] = lodError;
  return j;
}

bake::BakeOptions BakeRequest::bakeOptions(gl::Backend backend) const {
  bake::BakeOptions o;
  o.objects = objects;
  o.res = res;
  o.cube = cube;
  o.padding = padding;
  o.backend = backend;
  o.threads = 1;
  o.method = method;
  o.boundary = boundary;
  o.lodErrorTexels = lodError;
  return o;
}

BakeRequest parseJsonRequest(std::string_view body) {
  const json j = json::parse(body, nullptr, false);
  if (j.is_discarded()) bad("the request body is not valid JSON");
  BakeRequest r;
  readOptions(j, r, true);
  if (!j.contains("scene"))
    bad("'scene' is required: a .glb or .gltf path under the server's --root");
  return r;
}

BakeRequest requestFromOptions(const json& options) {
  BakeRequest r;
  readOptions(options, r, false);
  return r;
}

BakeRequest parseUploadQuery(const std::multimap<std::string, std::string>& query) {
  static const std::set<std::string> known = {"object",   "res",    "cube", "padding",
                                              "boundary", "method", "name", "lod_error"};
  BakeRequest r;
  std::set<std::string> seen;
  for (const auto& [key, value] : query) {
    if (!known.count(key))
      bad("unknown query parameter '" + key +
          "' (known: object, res, cube, padding, boundary, method, name, lod_error)");
    if (key != "object" && !seen.insert(key).second)
      bad("query parameter '" + key + "' given more than once");
    if (key == "object") {
      if (value.empty() || !isUtf8(value)) bad("'object' must be a non-empty UTF-8 node name");
      r.objects.push_back(value);
    } else if (key == "res") {
      glm::ivec3 v;
      size_t start = 0;
      for (int c = 0; c < 3; ++c) {
        const size_t comma = value.find(',', start);
        if ((c < 2) != (comma != std::string::npos))
          bad("'res' must be three integers X,Y,Z, not '" + value + "'");
        v[c] = parseInt(value.substr(start, c < 2 ? comma - start : std::string::npos), "res");
        start = comma + 1;
      }
      checkRes(v, "res");
      r.res = v;
    } else if (key == "cube") {
      r.cube = parseInt(value, "cube");
      checkCube(*r.cube, "cube");
    } else if (key == "padding") {
      r.padding = parseNumber(value, "padding");
      checkPadding(*r.padding, "padding");
    } else if (key == "boundary") {
      r.boundary = boundaryFrom(value, "boundary");
    } else if (key == "method") {
      r.method = methodFrom(value, "method");
    } else if (key == "lod_error") {
      r.lodError = parseNumber(value, "lod_error");
      checkLodError(r.lodError, "lod_error");
    } else if (key == "name") {
      if (value.empty() || value.size() > 1024 || !isUtf8(value))
        bad("'name' must hold 1..1024 bytes of UTF-8");
      r.name = value;
    }
  }
  return r;
}

}  // namespace aof::server
