#include "bake_gl/face_clip.h"

#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace aof::bake {
namespace {

TEST(FaceClip, AxesAreTheCubeFaces) {
  EXPECT_TRUE(matchesCubeFaces(kFaceAxes));
}

TEST(FaceClip, OutcodesAreTheClipPositionsOutcodes) {
  const glm::vec3 p(0.3f, -0.2f, 1.0f);  // in front of +Z (face 4), inside its frustum
  glm::vec2 tile[6]{};
  const uint32_t code = clipOutcodes(p, 16.0f, tile);
  for (int f = 0; f < 6; ++f) {
    const glm::vec4 q = clipPosition(f, p, -1.0f, 0.0f);
    const uint32_t expect = (q.x < -q.w ? 1u : 0u) | (q.x > q.w ? 2u : 0u) |
                            (q.y < -q.w ? 4u : 0u) | (q.y > q.w ? 8u : 0u) |
                            (q.w <= 0.0f ? kBehind : 0u);
    EXPECT_EQ(code >> (kOutcodeBits * f) & 31u, expect) << "face " << f;
  }
  EXPECT_EQ(code >> (kOutcodeBits * 4) & 31u, 0u);
  EXPECT_FLOAT_EQ(tile[4].x, (-0.3f / 1.0f + 1.0f) * 16.0f);
  EXPECT_FLOAT_EQ(tile[4].y, (-0.2f + 1.0f) * 16.0f);
}

#if defined(__SSE2__)
// The fast path gives the reference's bits and floats, on random points and on the cases where
// a comparison is a tie: on a frustum's side planes (|x| = |y| and so on), on the planes of the
// eye (a zero, of either sign), at the eye itself.
TEST(FaceClip, SseEqualsTheReferenceBitForBit) {
  std::vector<glm::vec3> points;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  for (int k = 0; k < 20000; ++k) points.push_back({u(rng), u(rng), u(rng)});
  const float values[] = {0.0f, -0.0f, 1.0f, -1.0f, 0.5f, -0.5f, 1e-30f, -1e-30f, 3e38f};
  for (float x : values)
    for (float y : values)
      for (float z : values) points.push_back({x, y, z});
  for (int k = 0; k < 2000; ++k) {
    const float a = u(rng), b = u(rng);
    points.push_back({a, a, b});
    points.push_back({a, -a, b});
    points.push_back({b, a, -a});
    points.push_back({a, b, a});
  }
  for (const glm::vec3& p : points) {
    glm::vec2 reference[6], fast[6];
    for (int f = 0; f < 6; ++f) reference[f] = fast[f] = glm::vec2(-7.0f);
    const uint32_t expect = clipOutcodes(p, 16.0f, reference);
    const uint32_t got = clipOutcodesSse(p, 16.0f, fast);
    ASSERT_EQ(got, expect) << p.x << " " << p.y << " " << p.z;
    for (int f = 0; f < 6; ++f) {
      if (expect >> (kOutcodeBits * f) & kBehind) continue;  // not defined there
      ASSERT_EQ(std::memcmp(&reference[f], &fast[f], sizeof(glm::vec2)), 0)
          << "face " << f << " at " << p.x << " " << p.y << " " << p.z;
    }
  }
}
#endif

}  // namespace
}  // namespace aof::bake
