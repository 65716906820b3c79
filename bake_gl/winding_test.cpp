// The winding probe (inside / outside closed geometry) and what the field bake does with it.
#include <cstring>

#include <gtest/gtest.h>

#include "bake_gl/cone.h"
#include "bake_gl/field_baker.h"
#include "bake_gl/winding.h"
#include "base/shapes.h"

namespace aof::bake {
namespace {

struct Probe {
  WeldedMesh welded;
  std::vector<uint8_t> closed;
  WindingProbe probe;
  explicit Probe(const TriangleMesh& m)
      : welded(weldPositions(m, glm::dvec3(0.0))),
        closed(closedComponentTriangles(welded.positions, welded.indices)),
        probe(welded.positions, welded.indices, closed, m.bounds()) {}
};

TEST(Winding, InsideOutsideAndUnknownOnTheSurface) {
  // shapes::box gives each face its own vertices (for its normals); welding closes it.
  const Probe b(shapes::box({-1.0, -0.5, -2.0}, {1.0, 0.5, 2.0}));
  ASSERT_FALSE(b.probe.empty());
  EXPECT_EQ(b.probe.side({0.1, 0.2, -0.3}), WindingProbe::Side::Inside);
  EXPECT_EQ(b.probe.side({0.0, 0.0, 0.0}), WindingProbe::Side::Inside);
  EXPECT_EQ(b.probe.side({0.99, 0.49, 1.99}), WindingProbe::Side::Inside);
  EXPECT_EQ(b.probe.side({1.5, 0.2, 0.0}), WindingProbe::Side::Outside);
  EXPECT_EQ(b.probe.side({0.0, -3.0, 0.0}), WindingProbe::Side::Outside);
  // On a face, an edge or a vertex no ray can count the crossing for sure.
  EXPECT_EQ(b.probe.side({1.0, 0.1, 0.2}), WindingProbe::Side::Unknown);
  EXPECT_EQ(b.probe.side({1.0, 0.5, 0.2}), WindingProbe::Side::Unknown);
  EXPECT_EQ(b.probe.side({1.0, 0.5, 2.0}), WindingProbe::Side::Unknown);
}

TEST(Winding, NestedOpenAndInsideOut) {
  TriangleMesh nested = shapes::box({-1, -1, -1}, {1, 1, 1});
  nested.append(shapes::box({-0.3, -0.3, -0.3}, {0.3, 0.3, 0.3}), glm::dmat4(1.0));
  const Probe n(nested);
  EXPECT_EQ(n.probe.side({0.0, 0.0, 0.0}), WindingProbe::Side::Inside);  // winding 2
  EXPECT_EQ(n.probe.side({0.6, 0.1, 0.1}), WindingProbe::Side::Inside);  // winding 1
  EXPECT_EQ(n.probe.side({2.0, 0.1, 0.1}), WindingProbe::Side::Outside);

  // An open quad and an inside-out box have no closed, outward-facing component.
  EXPECT_TRUE(Probe(shapes::quadY(0.0, 1.0)).probe.empty());
  TriangleMesh inward = shapes::box({-1, -1, -1}, {1, 1, 1});
  for (size_t k = 0; k < inward.indices.size(); k += 3)
    std::swap(inward.indices[k + 1], inward.indices[k + 2]);
  EXPECT_TRUE(Probe(inward).probe.empty());
}

FieldBakeRequest boxRequest(const TriangleMesh& m, Method method, bool cullInterior) {
  FieldBakeRequest r;
  r.object = &m;
  r.res = glm::ivec3(10);
  r.box = Box{glm::dvec3(-2.0), glm::dvec3(2.0)};
  r.cube = 16;
  r.method = method;
  r.cullInterior = cullInterior;
  return r;
}

// Voxels proven inside are not rendered; where nothing is nested, a render would have called
// them interior too, so after the fix-up the field is the same (up to the raster method's
// rounding, which depends on where in its atlas a voxel is drawn; no centre lies on a face).
TEST(Winding, FieldBakeSkipsProvenInteriorVoxels) {
  const TriangleMesh cube = shapes::box({-1.1, -0.9, -0.95}, {0.9, 1.1, 1.05});
  GlWorkerPool pool(gl::Backend::Egl, 1);
  for (Method method : {Method::Raster, Method::Naive}) {
    const FieldBakeResult all = bakeField(pool, boxRequest(cube, method, false));
    const FieldBakeResult skipped = bakeField(pool, boxRequest(cube, method, true));
    EXPECT_EQ(all.provenInteriorVoxels, 0u);
    EXPECT_EQ(all.renderedVoxels, all.field.voxelCount());
    EXPECT_EQ(skipped.provenInteriorVoxels, 125u);  // 5^3 centres lie inside
    EXPECT_EQ(skipped.renderedVoxels + skipped.provenInteriorVoxels, skipped.field.voxelCount());
    EXPECT_EQ(all.interiorVoxels, skipped.interiorVoxels);
    for (size_t i = 0; i < all.field.voxelCount(); ++i) {
      if (method == Method::Naive)
        EXPECT_EQ(all.field.voxels[i], skipped.field.voxels[i]) << i;
      else
        EXPECT_NEAR(all.field.voxels[i].w, skipped.field.voxels[i].w, 0.01) << i;
    }
  }
}

// Nested geometry: a voxel inside the outer box between two slabs nested in it sees their
// front faces over most of its sphere, so a render calls it exterior (and its fully covered
// cone would leak onto the surfaces); proven inside, it is interior.
TEST(Winding, NestedGeometryIsInteriorWhenProvenInside) {
  TriangleMesh nested = shapes::box({-3.0, -3.0, -3.0}, {3.0, 3.0, 3.0});
  nested.append(shapes::box({0.2, -2.5, -2.5}, {0.45, 2.5, 2.5}), glm::dmat4(1.0));
  nested.append(shapes::box({-0.45, -2.5, -2.5}, {-0.2, 2.5, 2.5}), glm::dmat4(1.0));
  GlWorkerPool pool(gl::Backend::Egl, 1);
  FieldBakeRequest r = boxRequest(nested, Method::Raster, false);
  r.box =
      Box{glm::dvec3(-1.0), glm::dvec3(1.0)};  // every centre inside the outer box, none on a face
  const FieldBakeResult all = bakeField(pool, r);
  r.cullInterior = true;
  const FieldBakeResult skipped = bakeField(pool, r);
  EXPECT_LT(all.interiorVoxels, all.field.voxelCount());
  EXPECT_EQ(skipped.interiorVoxels, skipped.field.voxelCount());
  EXPECT_EQ(skipped.provenInteriorVoxels, skipped.field.voxelCount());
  EXPECT_EQ(skipped.renderedVoxels, 0u);
}

TEST(Winding, InsideClosedGeometryIsInterior) {
  EXPECT_TRUE(isInterior(insideClosedGeometry()));
  const Cone c = toCone(insideClosedGeometry());
  EXPECT_EQ(c.A, 1.0f);
  EXPECT_EQ(c.axis, glm::vec3(0.0f));
}

}  // namespace
}  // namespace aof::bake
