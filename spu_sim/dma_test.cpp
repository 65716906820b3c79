#include "spu_sim/dma.h"

#include <gtest/gtest.h>

#include <cstring>
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

namespace aof::spu {
namespace {

class MfcTest : public ::testing::Test {
 protected:
  void SetUp() override {
    gbuffer = memory.allocate("gbuffer", 64 * kKiB);
    auto bytes = memory.hostSpan<std::uint8_t>(gbuffer);
    for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 7 + 1);
    output = memory.allocate("ao out", 16 * kKiB);
    mfc.beginJob("tile 0");
    tile = ls.allocate("tile", 32 * kKiB, 128);
  }

  std::uint8_t gbufferByte(std::size_t offset) {
    return memory.hostSpan<std::uint8_t>(gbuffer)[offset];
  }

  // Runs `command`, expects a DmaError whose message holds every fragment.
  void expectDmaError(const std::function<void()>& command,
                      std::initializer_list<std::string> fragments) {
    try {
      command();
      ADD_FAILURE() << "expected a DmaError";
    } catch (const DmaError& e) {
      const std::string message = e.what();
      for (const std::string& fragment : fragments) {
        EXPECT_NE(message.find(fragment), std::string::npos)
            << "'" << fragment << "' not in: " << message;
      }
    }
  }

  MainMemory memory;
  LocalStore ls;
  Mfc mfc{ls, memory};
  Ea gbuffer = 0;
  Ea output = 0;
  LsBuffer tile;
};

TEST_F(MfcTest, RegionsAreAlignedNonOverlappingAndStartAt0x10000) {
  EXPECT_EQ(gbuffer, MainMemory::kFirstRegionEa);
  EXPECT_EQ(output % 128, 0u);
  EXPECT_GE(output, gbuffer + 64 * kKiB);
  std::vector<std::byte> host(100);
  const Ea mapped = memory.map("host", host);
  EXPECT_EQ(mapped % 128, 0u);
  EXPECT_GE(mapped, output + 16 * kKiB);
  EXPECT_EQ(memory.hostBytes(mapped).data(), host.data());
}

TEST_F(MfcTest, GetLandsAtTheWait) {
  mfc.get(tile, 0, gbuffer, 4096, 3, "positions");
  auto bytes = ls.span<std::uint8_t>(tile);
  EXPECT_EQ(bytes[1], 0u) << "bytes arrived before the wait";
  mfc.waitTags(1u << 3);
  for (std::size_t i = 0; i < 4096; ++i) ASSERT_EQ(bytes[i], gbufferByte(i));
}

TEST_F(MfcTest, MissingWaitReadsStaleBytes) {
  auto bytes = ls.span<std::uint8_t>(tile);
  std::memset(bytes.data(), 0xAB, 256);
  mfc.get(tile, 0, gbuffer, 256, 1, "normals");
  mfc.waitTags(1u << 2);  // the wrong tag
  EXPECT_EQ(bytes[10], 0xABu);
  mfc.waitTags(1u << 1);
  EXPECT_EQ(bytes[10], gbufferByte(10));
}

TEST_F(MfcTest, PutReadsLocalStoreAtTheWait) {
  auto bytes = ls.span<std::uint8_t>(tile);
  std::memset(bytes.data(), 0x11, 128);
  mfc.put(tile, 0, output, 128, 5, "ao");
  std::memset(bytes.data(), 0x22, 128);
  EXPECT_EQ(memory.hostSpan<std::uint8_t>(output)[0], 0u);
  mfc.waitTags(1u << 5);
  EXPECT_EQ(memory.hostSpan<std::uint8_t>(output)[0], 0x22u);
}

TEST_F(MfcTest, UnwaitedCommandsCompleteAtEndOfJobAndAreCounted) {
  auto bytes = ls.span<std::uint8_t>(tile);
  std::memset(bytes.data(), 0x5A, 64);
  mfc.put(tile, 0, output, 64, 0, "ao");
  mfc.get(tile, 1024, gbuffer, 32, 1, "depth");
  mfc.waitTags(1u << 1);
  mfc.put(tile, 256, output + 256, 16, 2, "ao tail");
  const JobTrace trace = mfc.endJob();
  EXPECT_EQ(trace.stats.unwaitedCommands, 2u);
  EXPECT_EQ(trace.stats.commands, 3u);
  EXPECT_EQ(trace.stats.bytesIn, 32u);
  EXPECT_EQ(trace.stats.bytesOut, 80u);
  EXPECT_EQ(memory.hostSpan<std::uint8_t>(output)[63], 0x5Au);
  EXPECT_FALSE(mfc.inJob());
}

TEST_F(MfcTest, SmallTransfersOfOneTwoFourEightBytes) {
  for (std::uint32_t size : {1u, 2u, 4u, 8u}) {
    const std::uint32_t offset = 16 * size + size;  // low 4 bits == size, naturally aligned
    mfc.get(tile, offset, gbuffer + offset, size, 0, "scalar");
  }
  mfc.waitTags(1);
  auto bytes = ls.span<std::uint8_t>(tile);
  EXPECT_EQ(bytes[17], gbufferByte(17));
  EXPECT_EQ(bytes[136], gbufferByte(136));
  EXPECT_EQ(bytes[143], gbufferByte(143));
}

TEST_F(MfcTest, ListGathersWithEachElementFollowingThePrevious) {
  const std::vector<DmaListElement> list = {{128, std::uint32_t(gbuffer + 4096)},
                                            {256, std::uint32_t(gbuffer)},
                                            {16, std::uint32_t(gbuffer + 8192)}};
  mfc.getl(tile, 128, gbuffer, list, 4, "rows");
  mfc.waitTags(1u << 4);
  auto bytes = ls.span<std::uint8_t>(tile);
  EXPECT_EQ(bytes[128], gbufferByte(4096));
  EXPECT_EQ(bytes[128 + 127], gbufferByte(4096 + 127));
  EXPECT_EQ(bytes[256], gbufferByte(0));
  EXPECT_EQ(bytes[512], gbufferByte(8192));
  EXPECT_EQ(bytes[527], gbufferByte(8207));
  const JobTrace trace = mfc.endJob();
  ASSERT_EQ(trace.ops.size(), 2u);
  const auto& op = std::get<DmaCommandOp>(trace.ops[0].op);
  EXPECT_EQ(op.kind, DmaKind::GetList);
  EXPECT_EQ(op.size, 400u);
  ASSERT_EQ(op.elements.size(), 3u);
  EXPECT_EQ(op.elements[1].lsAddress, tile.lsAddress + 256);
  EXPECT_EQ(op.elements[2].lsAddress, tile.lsAddress + 512);
  EXPECT_EQ(op.elements[2].ea, gbuffer + 8192);
  EXPECT_EQ(trace.stats.listElements, 3u);
}

TEST_F(MfcTest, PutListScatters) {
  auto bytes = ls.span<std::uint8_t>(tile);
  for (int i = 0; i < 64; ++i) bytes[i] = std::uint8_t(200 + i % 50);
  const std::vector<DmaListElement> list = {{32, std::uint32_t(output + 1024)},
                                            {32, std::uint32_t(output)}};
  mfc.putl(tile, 0, output, list, 7, "scatter");
  mfc.waitTags(1u << 7);
  EXPECT_EQ(memory.hostSpan<std::uint8_t>(output)[1024], bytes[0]);
  EXPECT_EQ(memory.hostSpan<std::uint8_t>(output)[0], bytes[32]);
}

// ---- every MFC rule, broken once --------------------------------------------------------

TEST_F(MfcTest, TagOutOfRange) {
  expectDmaError([&] { mfc.get(tile, 0, gbuffer, 128, 32, "positions"); },
                 {"get 'positions'", "tag 32", "tag must be in 0..31", "size 128"});
}

TEST_F(MfcTest, SizeZero) {
  expectDmaError([&] { mfc.put(tile, 0, output, 0, 1, "ao"); },
                 {"put 'ao'", "size 0 is not a transfer"});
}

TEST_F(MfcTest, SizeAbove16KiB) {
  expectDmaError([&] { mfc.get(tile, 0, gbuffer, 16400, 1, "big"); },
                 {"get 'big'", "size 16400", "at most 16384 bytes"});
}

TEST_F(MfcTest, SizeNeitherSmallNorMultipleOf16) {
  expectDmaError([&] { mfc.get(tile, 0, gbuffer, 24, 1, "odd"); },
                 {"size 24", "size must be 1, 2, 4 or 8 bytes or a multiple of 16 bytes"});
  expectDmaError([&] { mfc.get(tile, 0, gbuffer, 3, 1, "odd"); },
                 {"size 3", "multiple of 16 bytes"});
}

TEST_F(MfcTest, SmallTransferNotNaturallyAligned) {
  expectDmaError([&] { mfc.get(tile, 2, gbuffer + 2, 4, 1, "word"); },
                 {"get 'word'", "LS 0x8002", "EA 0x10002",
                  "4-byte transfer needs LS address and EA naturally aligned"});
}

TEST_F(MfcTest, SmallTransferLowFourBitsDiffer) {
  expectDmaError([&] { mfc.get(tile, 4, gbuffer + 8, 4, 1, "word"); },
                 {"LS 0x8004", "EA 0x10008", "same low 4 bits"});
}

TEST_F(MfcTest, LargeTransferNotQuadwordAligned) {
  expectDmaError([&] { mfc.get(tile, 8, gbuffer, 32, 1, "rows"); },
                 {"LS 0x8008", "16-byte aligned"});
  expectDmaError([&] { mfc.put(tile, 0, output + 8, 32, 1, "rows"); },
                 {"put 'rows'", "16-byte aligned"});
}

TEST_F(MfcTest, LsRangeOutsideTheBuffer) {
  expectDmaError([&] { mfc.get(tile, 32 * kKiB - 64, gbuffer, 128, 1, "tail"); },
                 {"get 'tail'", "outside LsBuffer 'tile'"});
}

TEST_F(MfcTest, LsRangeOutsideTheLocalStore) {
  const LsBuffer beyond{ls.capacity() - 64, 128, "beyond"};
  expectDmaError([&] { mfc.get(beyond, 0, gbuffer, 128, 1, "beyond"); },
                 {"outside the local store"});
}

TEST_F(MfcTest, BufferNotAllocatedInThisJob) {
  const LsBuffer stale = tile;
  mfc.endJob();
  mfc.beginJob("tile 1");
  expectDmaError([&] { mfc.get(stale, 0, gbuffer, 128, 1, "stale"); },
                 {"'tile' is not allocated in the current job"});
}

TEST_F(MfcTest, BusErrorPastTheEndOfARegion) {
  expectDmaError([&] { mfc.get(tile, 0, gbuffer + 64 * kKiB - 64, 128, 1, "overrun"); },
                 {"get 'overrun'", "bus error", "region 'gbuffer'", "runs past its end"});
}

TEST_F(MfcTest, BusErrorOutsideEveryRegion) {
  expectDmaError([&] { mfc.put(tile, 0, 0x100, 128, 1, "wild"); },
                 {"put 'wild'", "bus error", "no main-memory region"});
  expectDmaError([&] { mfc.get(tile, 0, gbuffer + 64 * kKiB + 128, 128, 1, "guard"); },
                 {"bus error"});
}

TEST_F(MfcTest, EmptyList) {
  expectDmaError([&] { mfc.getl(tile, 0, gbuffer, {}, 1, "nothing"); },
                 {"getl 'nothing'", "1..2048 elements"});
}

TEST_F(MfcTest, ListLongerThan2048Elements) {
  std::vector<DmaListElement> list(2049, DmaListElement{16, std::uint32_t(gbuffer)});
  expectDmaError([&] { mfc.getl(tile, 0, gbuffer, list, 1, "long"); },
                 {"getl 'long'", "1..2048 elements", "2049"});
}

TEST_F(MfcTest, ListElementRulesNameTheElement) {
  const std::vector<DmaListElement> list = {{128, std::uint32_t(gbuffer)},
                                            {128, std::uint32_t(gbuffer + 128)},
                                            {100, std::uint32_t(gbuffer + 256)}};
  expectDmaError([&] { mfc.getl(tile, 0, gbuffer, list, 2, "rows"); },
                 {"getl 'rows' element 2 of 3", "LS 0x8100", "EA 0x10100", "size 100", "tag 2",
                  "multiple of 16"});
  const std::vector<DmaListElement> tooBig = {{16, std::uint32_t(gbuffer)},
                                              {20000, std::uint32_t(gbuffer)}};
  expectDmaError([&] { mfc.putl(tile, 0, output, tooBig, 2, "rows"); },
                 {"putl 'rows' element 1 of 2", "at most 16384 bytes"});
}

TEST_F(MfcTest, ListElementAfterSmallOneMustStillBeAligned) {
  // The second element's LS address is the first's plus 8: not 16-byte aligned.
  const std::vector<DmaListElement> list = {{8, std::uint32_t(gbuffer)},
                                            {16, std::uint32_t(gbuffer + 16)}};
  expectDmaError([&] { mfc.getl(tile, 0, gbuffer, list, 2, "mixed"); },
                 {"element 1 of 2", "LS 0x8008", "16-byte aligned"});
}

TEST_F(MfcTest, ListElementCrossingFourGiB) {
  const std::vector<DmaListElement> list = {{32, 0xFFFF'FFF0u}};
  expectDmaError([&] { mfc.getl(tile, 0, gbuffer, list, 2, "wrap"); },
                 {"element 0 of 1", "4 GiB EA boundary"});
}

TEST_F(MfcTest, ListElementBusError) {
  const std::vector<DmaListElement> list = {{128, std::uint32_t(gbuffer)}, {128, 0x200}};
  expectDmaError([&] { mfc.getl(tile, 0, gbuffer, list, 2, "gather"); },
                 {"element 1 of 2", "bus error"});
}

TEST_F(MfcTest, WaitOnEmptyMask) {
  expectDmaError([&] { mfc.waitTags(0); }, {"waitTags", "tag mask 0"});
}

TEST_F(MfcTest, SeventeenOutstandingCommandsAreNotAnError) {
  for (int i = 0; i < 20; ++i) mfc.get(tile, 128 * i, gbuffer + 128 * i, 128, 0, "line");
  mfc.waitTags(1);
  const JobTrace trace = mfc.endJob();
  EXPECT_EQ(trace.stats.peakUnwaited, 20u);
  EXPECT_EQ(trace.stats.unwaitedCommands, 0u);
}

// ---- the trace ---------------------------------------------------------------------------

TEST_F(MfcTest, TraceIsInProgramOrderWithPhases) {
  {
    Mfc::PrefetchableInput prefetch(mfc);
    mfc.get(tile, 0, gbuffer, 4096, 0, "positions");
    mfc.recordCompute(40, "build list");
  }
  mfc.waitTags(1);
  mfc.recordCompute(1000, "shade");
  mfc.put(tile, 0, output, 1024, 1, "ao");
  mfc.waitTags(2);
  const JobTrace trace = mfc.endJob();
  EXPECT_EQ(trace.label, "tile 0");
  ASSERT_EQ(trace.ops.size(), 6u);
  EXPECT_EQ(trace.ops[0].phase, JobPhase::PrefetchableInput);
  EXPECT_EQ(trace.ops[1].phase, JobPhase::PrefetchableInput);
  EXPECT_EQ(trace.ops[2].phase, JobPhase::Body);
  EXPECT_EQ(std::get<DmaCommandOp>(trace.ops[0].op).label, "positions");
  EXPECT_EQ(std::get<ComputeOp>(trace.ops[1].op).cycles, 40u);
  EXPECT_EQ(std::get<WaitTagsOp>(trace.ops[2].op).tagMask, 1u);
  EXPECT_EQ(std::get<ComputeOp>(trace.ops[3].op).label, "shade");
  const auto& put = std::get<DmaCommandOp>(trace.ops[4].op);
  EXPECT_EQ(put.kind, DmaKind::Put);
  EXPECT_EQ(put.ea, output);
  EXPECT_EQ(put.lsAddress, tile.lsAddress);
  EXPECT_EQ(put.tag, 1u);
  EXPECT_EQ(trace.prefetchInputLsBytes, tile.size);
  EXPECT_EQ(trace.lsBytesUsed, ls.used());
}

TEST_F(MfcTest, PrefetchableInputIsAPrefixOfGetsAndCompute) {
  {
    Mfc::PrefetchableInput prefetch(mfc);
    EXPECT_THROW(mfc.put(tile, 0, output, 128, 0, "ao"), std::logic_error);
    EXPECT_THROW(mfc.waitTags(1), std::logic_error);
    EXPECT_THROW(Mfc::PrefetchableInput nested(mfc), std::logic_error);
  }
  mfc.get(tile, 0, gbuffer, 128, 0, "body get");
  EXPECT_THROW(Mfc::PrefetchableInput late(mfc), std::logic_error);
}

TEST(Mfc, CommandsOutsideAJobAreRefused) {
  MainMemory memory;
  LocalStore ls;
  Mfc mfc(ls, memory);
  const Ea ea = memory.allocate("x", 1024);
  EXPECT_THROW(mfc.get(LsBuffer{}, 0, ea, 16, 0, "x"), std::logic_error);
  mfc.beginJob("a");
  EXPECT_THROW(mfc.beginJob("b"), std::logic_error);
}

TEST(Mfc, BeginJobResetsTheLocalStore) {
  MainMemory memory;
  LocalStore ls;
  Mfc mfc(ls, memory);
  mfc.beginJob("a");
  ls.allocate("x", 1000);
  mfc.endJob();
  mfc.beginJob("b");
  EXPECT_EQ(ls.used(), ls.reserve());
}

}  // namespace
}  // namespace aof::spu
