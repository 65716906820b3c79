// The G-buffer pass: what each pixel holds is the nearest surface.
#include "gbuffer/gbuffer_renderer.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "base/camera.h"
#include "base/scene.h"
#include "gl/context.h"

namespace aof {
namespace {

// scenes/box_plane: a closed box [-0.5, 0, -0.4]..[0.5, 0.6, 0.4] on a 40 x 40 ground. Seen
// from outside, a box pixel must lie on a face whose outward normal is the pixel's normal (a
// back face drawn over a front one lies on the far face with its normal turned to the eye).
TEST(GBuffer, ClosedBoxShowsOnlyItsFrontFacesUpToTheEdges) {
  const Scene scene = Scene::load(AOFIELD_SOURCE_DIR "/scenes/box_plane/box_plane.gltf");
  const int box = scene.findNode("Box");
  const glm::dvec3 lo(-0.5, 0.0, -0.4), hi(0.5, 0.6, 0.4);
  auto ctx = gl::createContext(gl::Backend::Egl);
  // Near, far (a narrow view from 12 units: the depth resolution the old projection lacked)
  // and grazing.
  for (const std::string camera : {"Camera", "eye=7,6,8;target=0,0.3,0;up=0,1,0;fov=6",
                                   "eye=3.1,0.9,0.2;target=0,0.3,0;up=0,1,0;fov=30"}) {
    const GBuffer g = renderGBuffer(*ctx, scene, resolveCamera(scene, camera, 320, 180));
    size_t boxPixels = 0, wrong = 0;
    for (int y = 0; y < g.height(); ++y)
      for (int x = 0; x < g.width(); ++x) {
        if (g.objectId[g.index(x, y)] != static_cast<uint32_t>(box)) continue;
        ++boxPixels;
        const glm::dvec3 n(g.normal[g.index(x, y)]);
        const glm::dvec3 p = g.worldPoint(x, y);
        int axis = 0;
        for (int a = 1; a < 3; ++a)
          if (std::abs(n[a]) > std::abs(n[axis])) axis = a;
        const double plane = n[axis] > 0 ? hi[axis] : lo[axis];
        if (std::abs(p[axis] - plane) > 1e-3) ++wrong;
      }
    EXPECT_GT(boxPixels, 1000u) << camera;
    EXPECT_EQ(wrong, 0u) << camera << ": " << wrong << " of " << boxPixels
                         << " box pixels show a back face";
  }
}

}  // namespace
}  // namespace aof
