// A toy tile kernel written the way the apply kernels will be: a template over the machine,
// talking to the outside only through its Mfc, run on both machines.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "spu_sim/compute_segment.h"
#include "spu_sim/dma.h"
#include "spu_sim/simd.h"
#include "spu_sim/timing.h"

namespace aof::spu {
namespace {

template <SpuMachine M>
void scaleTile(M& m, Mfc& mfc, Ea input, Ea output, std::uint32_t bytes) {
  LocalStore& ls = mfc.localStore();
  const LsBuffer in = ls.allocate("in", bytes, 128);
  const LsBuffer out = ls.allocate("out", bytes, 128);
  {
    Mfc::PrefetchableInput prefetch(mfc);
    mfc.get(in, 0, input, bytes, 0, "in");
  }
  mfc.waitTags(1u << 0);
  computeSegment(m, mfc, "scale", [&] {
    const auto scale = m.splats(0.5f);
    const auto one = m.splats(1.0f);
    const auto src = ls.span<const std::byte>(in);
    const auto dst = ls.span<std::byte>(out);
    for (std::size_t offset = 0; offset < bytes; offset += 16) {
      m.store(dst, offset, m.madd(m.loadF4(src, offset), scale, one));
      m.scalarOp(Pipe::Even, 2);  // the offset increment
      m.branch(true);
    }
  });
  mfc.put(out, 0, output, bytes, 1, "out");
  mfc.waitTags(1u << 1);
}

template <SpuMachine M>
std::vector<JobTrace> runFrame(M& m, MainMemory& memory, Ea input, Ea output, int tiles,
                               std::uint32_t tileBytes) {
  LocalStore ls;
  Mfc mfc(ls, memory);
  std::vector<JobTrace> traces;
  for (int tile = 0; tile < tiles; ++tile) {
    mfc.beginJob("tile " + std::to_string(tile));
    scaleTile(m, mfc, input + tile * tileBytes, output + tile * tileBytes, tileBytes);
    traces.push_back(mfc.endJob());
  }
  return traces;
}

TEST(KernelFlow, BothMachinesWriteTheSameBytesAndOnlyCountingTimesThem) {
  constexpr int kTiles = 6;
  constexpr std::uint32_t kTileBytes = 4096;
  MainMemory memory;
  std::vector<float> host(kTiles * kTileBytes / 4);
  for (std::size_t i = 0; i < host.size(); ++i) host[i] = static_cast<float>(i) * 0.25f - 100.0f;
  const Ea input = memory.map("input", std::as_writable_bytes(std::span(host)));
  const Ea nativeOut = memory.allocate("native out", kTiles * kTileBytes);
  const Ea countingOut = memory.allocate("counting out", kTiles * kTileBytes);

  NativeMachine native;
  CountingMachine counting;
  const std::vector<JobTrace> untimed =
      runFrame(native, memory, input, nativeOut, kTiles, kTileBytes);
  const std::vector<JobTrace> timed =
      runFrame(counting, memory, input, countingOut, kTiles, kTileBytes);

  const auto a = memory.hostSpan<float>(nativeOut);
  const auto b = memory.hostSpan<float>(countingOut);
  ASSERT_EQ(0, std::memcmp(a.data(), b.data(), a.size_bytes()));
  EXPECT_EQ(a[10], host[10] * 0.5f + 1.0f);

  for (const JobTrace& trace : untimed) EXPECT_EQ(trace.ops.size(), 4u);  // no compute op
  ASSERT_EQ(timed[0].ops.size(), 5u);
  const auto& compute = std::get<ComputeOp>(timed[0].ops[2].op);
  // 256 quadwords: per iteration lqd, fma, stqd, the increment and the branch; the fma
  // waits for its load and the store for the fma, so about 6 + 6 + 1 cycles each.
  EXPECT_GT(compute.cycles, 256u * 12);
  EXPECT_LT(compute.cycles, 256u * 16);

  const Timeline frame = simulate(timed);
  EXPECT_EQ(frame.jobs.size(), std::size_t{kTiles});
  for (const JobTiming& job : frame.jobs)
    EXPECT_EQ(job.computeCycles, static_cast<double>(compute.cycles));
}

}  // namespace
}  // namespace aof::spu
