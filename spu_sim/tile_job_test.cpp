// The tile job's DMA planning: pieces that obey the MFC rules for any alignment, texture
// windows that cover the touched voxels once each; and the cycles of hand-counted kernel
// pieces, alone and unrolled.
#include "spu_sim/tile_job.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numeric>
#include <random>

#include <glm/gtc/matrix_transform.hpp>

#include "spu_sim/dma_list.h"
#include "spu_sim/simd_math.h"
#include "spu_sim/unrolled_machine.h"

namespace aof::spu {
namespace {

TEST(TileJob, AlignedPiecesObeyTheMfcRulesForEveryLeadAndLength) {
  MainMemory memory;
  const Ea out = memory.allocate("out", 4096);
  LocalStore ls;
  Mfc mfc(ls, memory);
  for (std::uint32_t lead = 0; lead < 32; ++lead)
    for (std::uint32_t bytes = 1; bytes <= 300; bytes += (bytes < 40 ? 1 : 37)) {
      mfc.beginJob("pieces");
      const LsBuffer src = ls.allocate("src", 512, 128);
      auto s = ls.span<std::uint8_t>(src);
      std::iota(s.begin(), s.end(), std::uint8_t{1});
      std::vector<DmaListElement> list;
      appendAlignedPieces(list, out + lead, bytes);
      std::uint32_t total = 0;
      for (const DmaListElement& e : list) total += e.size;
      ASSERT_EQ(total, bytes);
      std::memset(memory.hostBytes(out).data(), 0, 4096);
      // The LS range sits at the same address mod 16 as the EA: no DmaError, bytes land.
      ASSERT_NO_THROW(mfc.putl(src, lead, out, list, 0, "AO row"))
          << "lead " << lead << " bytes " << bytes;
      mfc.waitTags(1);
      mfc.endJob();
      const auto m = memory.hostSpan<std::uint8_t>(out);
      for (std::uint32_t i = 0; i < bytes; ++i) ASSERT_EQ(m[lead + i], std::uint8_t(lead + i + 1));
      EXPECT_EQ(m[lead + bytes], 0);
    }
}

FieldEvalRecord fieldOf(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  FieldEvalRecord f{};
  f.res[0] = x;
  f.res[1] = y;
  f.res[2] = z;
  f.rowPitch = (4 * x + 15) / 16 * 16;
  f.slicePitch = f.rowPitch * y;
  f.textureBytes = f.slicePitch * z;
  return f;
}

void expectWindowsCoverOnce(const FieldEvalRecord& f, const TouchedVoxels& t,
                            std::uint32_t budget) {
  const std::vector<TextureWindow> windows = planTextureWindows(f, t, budget, "test");
  ASSERT_FALSE(windows.empty());
  for (const TextureWindow& w : windows) {
    EXPECT_LE(w.bytes(), budget);
    const std::vector<DmaListElement> elements = textureWindowElements(f, w, 0x100000);
    EXPECT_LE(elements.size(), kMaxTextureListElements);
    std::uint64_t total = 0;
    for (const DmaListElement& e : elements) {
      EXPECT_LE(e.size, kMaxDmaTransferBytes);
      EXPECT_EQ(e.size % 16, 0u);
      total += e.size;
    }
    EXPECT_EQ(total, w.bytes());
  }
  // Every lower corner a receiver can have is owned by exactly one window, which also
  // holds its upper corner.
  for (std::uint32_t z = t.z0; z <= t.z1; ++z)
    for (std::uint32_t y = t.y0; y <= t.y1; ++y) {
      const std::uint32_t z1 = std::min(z + 1, f.res[2] - 1), y1 = std::min(y + 1, f.res[1] - 1);
      if (z1 > t.z1 || y1 > t.y1) continue;
      int owners = 0;
      for (const TextureWindow& w : windows)
        if (w.ownZ0 <= z && z <= w.ownZ1 && w.ownY0 <= y && y <= w.ownY1) {
          ++owners;
          EXPECT_TRUE(w.z0 <= z && z1 <= w.z1 && w.y0 <= y && y1 <= w.y1);
        }
      EXPECT_EQ(owners, 1) << "y " << y << " z " << z;
    }
}

TEST(TileJob, TextureWindowsCoverTheTouchedVoxelsOnce) {
  const FieldEvalRecord f = fieldOf(64, 64, 64);                // 1 MiB
  expectWindowsCoverOnce(f, {true, 3, 60, 5, 50}, 100 * 1024);  // whole rows, slabs of slices
  expectWindowsCoverOnce(f, {true, 0, 63, 0, 63}, 48 * 1024);
  expectWindowsCoverOnce(f, {true, 0, 63, 0, 63}, 4096);  // two slices of a few rows
  expectWindowsCoverOnce(f, {true, 7, 7, 9, 9}, 4096);    // one voxel row
  expectWindowsCoverOnce(fieldOf(3, 5, 200), {true, 0, 4, 0, 199}, 1024);
}

TEST(TileJob, ATextureSlotTooSmallForAnyWindowIsALocalStoreOverflow) {
  try {
    planTextureWindows(fieldOf(256, 256, 256), {true, 0, 255, 0, 255}, 2048, "Big");
    ADD_FAILURE() << "expected LocalStoreOverflow";
  } catch (const LocalStoreOverflow& e) {
    EXPECT_NE(std::string(e.what()).find("field 'Big'"), std::string::npos) << e.what();
  }
}

// Hand count, from values ready at cycle 0 (docs/timing-model.md's latencies):
//   frsqest  odd    issue 0, ready 4
//   fi       even   issue 4 (waits for the estimate), ready 11
//   fm x/2   even   issue 5, ready 11
//   fm       even   issue 11, ready 17
//   fnms     even   issue 17, ready 23
//   fma      even   issue 23, ready 29
TEST(KernelCycles, ReciprocalSqrtWithOneNewtonStepTakes29Cycles) {
  CountingMachine m;
  const MathConstants<CountingMachine> k(m);
  const auto x = m.splats(2.0f);
  m.reset();
  const auto y = reciprocalSqrt(m, k, x);
  const InstructionCounts c = m.counts();
  EXPECT_EQ(c.even, 5u);
  EXPECT_EQ(c.odd, 1u);
  EXPECT_EQ(c.drainedCycles, 29u);
  EXPECT_NEAR(CountingMachine::lanes(y)[0], 1.0f / std::sqrt(2.0f), 1e-6f);
}

// Two copies interleaved (Unrolled<_, 2>): both estimates first (frsqest 0 and 1, odd, ready
// 4 and 5), then their fi at 4 and 5 (ready 11, 12); fm 6, 7 (ready 12, 13); fm 12, 13; fnms
// 18, 19; fma 24, 25 (ready 30, 31). 31 cycles for both, where one after the other take 58.
TEST(KernelCycles, UnrollingTwoCopiesHidesTheLatency) {
  CountingMachine counting;
  Unrolled<CountingMachine, 2> m(counting);
  const MathConstants<Unrolled<CountingMachine, 2>> k(m);
  const auto x = m.splats(2.0f);
  counting.reset();
  reciprocalSqrt(m, k, x);
  const InstructionCounts c = counting.counts();
  EXPECT_EQ(c.instructions(), 12u);
  EXPECT_EQ(c.dualIssued, 0u);
  EXPECT_EQ(c.drainedCycles, 31u);
}

// A box's corners in camera space: centre + rotation (+-half).
FieldCullRecord turnedBox(const glm::dvec3& centre, const glm::dmat3& rotation,
                          const glm::dvec3& half) {
  FieldCullRecord r{};
  for (int c = 0; c < 8; ++c) {
    const glm::dvec3 corner{(c & 1) ? half.x : -half.x, (c & 2) ? half.y : -half.y,
                            (c & 4) ? half.z : -half.z};
    const glm::dvec3 p = centre + rotation * corner;
    r.cornerX[c] = static_cast<float>(p.x);
    r.cornerY[c] = static_cast<float>(p.y);
    r.cornerZ[c] = static_cast<float>(p.z);
  }
  return r;
}

bool misses(const FieldCullRecord& r, const TileFrustum& f) {
  NativeMachine native;
  Unrolled<NativeMachine, kUnroll> m(native);
  return fieldMissesTile(m, std::as_bytes(std::span(&r, 1)), f);
}

// A box turned 45 degrees about the view axis, seen from the front: its screen rectangle and
// depth range overlap a small frustum near the rectangle's corner, but the frustum lies outside
// one of the box's faces, which only the box-face planes show.
TEST(TileJob, TheBoxFacePlanesCullAFrustumBesideATurnedBox) {
  const double c = std::sqrt(0.5);
  const glm::dmat3 turn{glm::dvec3{c, c, 0}, glm::dvec3{-c, c, 0}, glm::dvec3{0, 0, 1}};
  const FieldCullRecord box =
      turnedBox({0, 0, -10}, turn, {1, 1, 1});  // a diamond of radius 1.41, depth 9..11
  // Rays with x/d, y/d in [0.11, 0.12] at depths 9..11: inside the diamond's rectangle
  // (|x|, |y| <= 1.41) but beyond its edge x + y = 1.41 (x + y >= 1.98 at depth 9).
  EXPECT_TRUE(misses(box, {0.11f, 0.12f, 0.11f, 0.12f, 9.0f, 11.0f}));
  EXPECT_FALSE(
      misses(box, {0.05f, 0.06f, 0.05f, 0.06f, 9.0f, 11.0f}));  // x + y <= 1.32 at depth 11: inside
}

// Conservative: whenever a point of the frustum (a pixel's ray at a depth within the bounds) is
// inside the box, the box is not culled (and the test does cull the many frustums that miss).
TEST(TileJob, FieldMissesTileNeverCullsABoxThatHoldsAPointOfTheFrustum) {
  std::mt19937 random(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int culled = 0, held = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const glm::dvec3 axis =
        glm::normalize(glm::dvec3(u(random), u(random), u(random)) + glm::dvec3(0, 0, 1e-3));
    const glm::dmat3 rotation = glm::dmat3(glm::rotate(glm::dmat4(1.0), 3.2 * u(random), axis));
    const glm::dvec3 half{0.2 + std::abs(u(random)), 0.2 + std::abs(u(random)),
                          0.05 + 0.3 * std::abs(u(random))};
    const double rx = 0.3 * u(random), ry = 0.3 * u(random), d = 6 + 2 * u(random);
    // Beside the frustum, at about its own size from it: hits, near misses and misses.
    const glm::dvec3 near{(rx + 0.01) * (d + 0.25), (ry + 0.01) * (d + 0.25), -(d + 0.25)};
    const FieldCullRecord box =
        turnedBox(near + 1.2 * glm::dvec3(u(random), u(random), u(random)), rotation, half);
    const TileFrustum f{static_cast<float>(rx), static_cast<float>(rx + 0.02),
                        static_cast<float>(ry), static_cast<float>(ry + 0.02),
                        static_cast<float>(d),  static_cast<float>(d + 0.5)};
    const glm::dmat3 objectFromCamera = glm::transpose(rotation);
    const glm::dvec3 corner0{box.cornerX[0], box.cornerY[0], box.cornerZ[0]};
    bool inside = false;
    for (int s = 0; s < 64 && !inside; ++s) {  // a 4 x 4 x 4 grid of the frustum's points
      const double px = f.rxMin + (f.rxMax - f.rxMin) * (s % 4) / 3.0;
      const double py = f.ryMin + (f.ryMax - f.ryMin) * (s / 4 % 4) / 3.0;
      const double pd = f.dMin + (f.dMax - f.dMin) * (s / 16) / 3.0;
      const glm::dvec3 q = objectFromCamera * (glm::dvec3(px * pd, py * pd, -pd) - corner0);
      inside = q.x >= 0 && q.y >= 0 && q.z >= 0 && q.x <= 2 * half.x && q.y <= 2 * half.y &&
               q.z <= 2 * half.z;
    }
    const bool m = misses(box, f);
    if (inside) {
      ++held;
      EXPECT_FALSE(m) << "trial " << trial;
    }
    culled += m;
  }
  EXPECT_GT(held, 400);
  EXPECT_GT(culled, 400);
}

}  // namespace
}  // namespace aof::spu
