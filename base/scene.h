// A glTF 2.0 scene as the tools see it: the node tree with world transforms, triangle
// meshes, cameras, and the nodes that ask for an AO field (extras.aofield) or decal
// (extras.aodecal).  Loading validates everything the later stages rely on.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "base/triangle_mesh.h"

namespace aof {

struct FieldSpec {  // extras.aofield; unset members take the baker's defaults
  std::optional<glm::ivec3> res;
  std::optional<double> padding;
};

struct DecalSpec {  // extras.aodecal
  std::optional<glm::ivec2> res;
  std::optional<glm::dvec4> plane;  // (nx, ny, nz, d) with n.x + d = 0 on the plane; unset = auto
  std::optional<double> height;
  std::optional<double>
      padding;  // margin around the object's footprint; unset = the baker's default
};

struct Node {
  std::string name;  // unique within the scene (see Scene::load)
  int parent = -1;
  std::vector<int> children;
  glm::dmat4 local{1.0};
  glm::dmat4 world{1.0};
  // Its mesh in meshes(): where the node poses the mesh (a skin, or morph weights that are not
  // all zero), a copy made for it at load time, posed and in the node's space like any other.
  int mesh = -1;
  // EXT_mesh_gpu_instancing: the mesh drawn once per transform, each in the node's space
  // (world * instance); unset when the node draws its mesh once, as it is.
  std::optional<std::vector<glm::dmat4>> instances;
  int camera = -1;
  bool inScene = false;  // reachable from the default scene
  std::optional<FieldSpec> field;
  std::optional<DecalSpec> decal;

  // Carries extras.aofield or extras.aodecal: an object with a field or decal of its own.
  bool isObject() const { return field.has_value() || decal.has_value(); }
};

// True when the linear part of `m` can be inverted, as placing a field or decal by it needs:
// no zero scale and no axes that (nearly) coincide, |det| > 1e-9 |c0| |c1| |c2|.
bool isInvertible(const glm::dmat4& m);
// True when every entry of `m` is finite.
bool isFinite(const glm::dmat4& m);

struct SkinInfluence {
  uint32_t joint;  // into its skin's joints
  float weight;
};

struct Mesh {
  std::string name;
  TriangleMesh geometry;  // every TRIANGLES (or strip / fan) primitive, merged
  // Morph targets: per target, each vertex's POSITION displacement (zero where its primitive's
  // target has none), and the mesh's default weights.
  std::vector<std::vector<glm::vec3>> targets;
  std::vector<double> weights;
  // JOINTS_n / WEIGHTS_n: vertex v's influences are influences[influenceStart[v] ..
  // influenceStart[v + 1]) (those of weight > 0); both empty when no primitive is skinned.
  std::vector<uint32_t> influenceStart;
  std::vector<SkinInfluence> influences;
};

struct CameraDef {
  std::string name;  // the name of the first node that uses it
  int node = -1;     // that node, or -1 when no node in the scene uses the camera
  double yfov = 0.8;
  std::optional<double> aspect;
  double znear = 0.01;
  std::optional<double> zfar;
};

class Scene {
 public:
  // Reads a .gltf or .glb file; throws aof::Error naming the file and the problem.
  static Scene load(const std::filesystem::path& path);
  // Reads a GLB (or glTF JSON) held in memory; external URIs resolve against baseDir.
  static Scene loadFromMemory(std::span<const std::byte> bytes, const std::string& displayName,
                              const std::filesystem::path& baseDir = {});

  const std::string& displayName() const { return displayName_; }
  const std::string& contentHash() const { return contentHash_; }  // SHA-256 of the file bytes
  // What loading accepted but the user should hear of (an extras member it does not know).
  const std::vector<std::string>& warnings() const { return warnings_; }
  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<Mesh>& meshes() const { return meshes_; }
  const std::vector<CameraDef>& cameras() const { return cameras_; }

  int findNode(const std::string& name) const;  // -1 if absent
  // The most triangles, and the most vertices, a scene may draw: every node (in the default
  // scene or not) and instance of each mesh counted.
  static constexpr size_t kMaxTriangles = size_t{1} << 26;

  // What the field or decal of the object rooted at `node` is baked from: its subtree in its
  // own space (its own transform left out), less the subtrees of descendants that are objects of
  // their own (Node::isObject), whose occlusion their own fields and decals carry; counting it
  // twice would double it.
  TriangleMesh objectGeometry(int node) const;
  // True when `node` is part of the object rooted at `object`: in its subtree and not in the
  // subtree of a descendant object.
  bool isInObject(int node, int object) const;
  // Every mesh instance of the default scene in world space; `nodeOfTriangle`, when given,
  // receives the node index of each triangle.
  TriangleMesh worldGeometry(std::vector<int>* nodeOfTriangle = nullptr) const;
  // True when `node` is `ancestor` or lies below it.
  bool isInSubtree(int node, int ancestor) const;
  Box worldBounds() const;

 private:
  void appendNodeMesh(TriangleMesh& out, int node, const glm::dmat4& transform) const;

  std::string displayName_;
  std::vector<std::string> warnings_;
  std::string contentHash_;
  std::vector<Node> nodes_;
  std::vector<Mesh> meshes_;
  std::vector<CameraDef> cameras_;
};

}  // namespace aof
