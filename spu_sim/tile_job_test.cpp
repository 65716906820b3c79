// The tile job's DMA planning: pieces that obey the MFC rules for any alignment, texture
// windows that cover the touched voxels once each; and the cycles of hand-counted kernel
// pieces, alone and unrolled.
#include "spu_sim/tile_job.h"

#include <gtest/gtest.h>

#include <cstring>
#include <numeric>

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
            ASSERT_NO_THROW(mfc.putl(src, lead, out, list, 0, "AO row")) << "lead " << lead << " bytes " << bytes;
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

void expectWindowsCoverOnce(const FieldEvalRecord& f, const TouchedVoxels& t, std::uint32_t budget) {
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

}  // namespace
}  // namespace aof::spu
