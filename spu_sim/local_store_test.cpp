#include "spu_sim/local_store.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

namespace aof::spu {
namespace {

TEST(LocalStore, ReserveIsTakenFirstAndBuffersAreAligned) {
  LocalStore ls;
  EXPECT_EQ(ls.capacity(), 256u * 1024u);
  EXPECT_EQ(ls.used(), 32u * 1024u);
  const LsBuffer a = ls.allocate("a", 20);
  EXPECT_EQ(a.lsAddress, 32u * 1024u);
  EXPECT_EQ(a.size, 20u);
  const LsBuffer b = ls.allocate("b", 16);
  EXPECT_EQ(b.lsAddress % 16, 0u);
  EXPECT_EQ(b.lsAddress, a.lsAddress + 32);
  const LsBuffer c = ls.allocate("c", 128, 128);
  EXPECT_EQ(c.lsAddress % 128, 0u);
  EXPECT_EQ(ls.used(), c.lsAddress + 128);
}

TEST(LocalStore, TheTopStackGrowsDownAndMeetsTheBottomAsAnOverflow) {
  LocalStore ls(LocalStoreConfig{64 * kKiB, 32 * kKiB});
  const LsBuffer low = ls.allocate("low", 1000, 128);
  const std::uint32_t mark = ls.mark();
  const LsBuffer high = ls.allocateTop("high", 300, 128);
  EXPECT_EQ(high.lsAddress % 128, 0u);
  EXPECT_LE(high.lsAddress + high.size, 64 * kKiB);
  EXPECT_GT(high.lsAddress, 64 * kKiB - 512);
  EXPECT_EQ(ls.used(), low.lsAddress + 1000 + (64 * kKiB - high.lsAddress));
  EXPECT_TRUE(ls.holds(high));
  ls.span<std::byte>(high)[0] = std::byte{7};
  // Scratch released from the bottom leaves the top alone.
  const LsBuffer scratch = ls.allocate("scratch", 2000);
  ls.release(mark);
  EXPECT_FALSE(ls.holds(scratch));
  EXPECT_TRUE(ls.holds(high));
  EXPECT_EQ(ls.span<std::byte>(high)[0], std::byte{7});
  // What is between the stacks is all there is.
  const std::uint32_t between = high.lsAddress - ls.mark();
  EXPECT_THROW(ls.allocate("too big", between + 1), LocalStoreOverflow);
  EXPECT_THROW(ls.allocateTop("too big", between + 1), LocalStoreOverflow);
  ls.allocateTop("fits", between / 2, 16);
  EXPECT_LE(ls.jobHighWater(), ls.capacity());
  EXPECT_GE(ls.jobHighWater(), ls.used());
  ls.reset();
  EXPECT_FALSE(ls.holds(high));
  EXPECT_EQ(ls.used(), ls.reserve());
  EXPECT_EQ(ls.jobHighWater(), ls.reserve());
  EXPECT_GT(ls.highWater(), ls.reserve());
}

TEST(LocalStore, BaseIsQuadwordAlignedOnTheHost) {
  LocalStore ls;
  const LsBuffer a = ls.allocate("a", 64, 128);
  const auto bytes = ls.span<std::byte>(a);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(bytes.data()) % 128, 0u);
}

TEST(LocalStore, OverflowNamesBufferSizeUseAndCapacity) {
  LocalStore ls(LocalStoreConfig{64 * kKiB, 32 * kKiB});
  ls.allocate("gbuffer tile", 16 * kKiB);
  try {
    ls.allocate("ao field", 20000);
    FAIL() << "expected LocalStoreOverflow";
  } catch (const LocalStoreOverflow& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("'ao field'"), std::string::npos) << message;
    EXPECT_NE(message.find("20000 bytes"), std::string::npos) << message;
    EXPECT_NE(message.find(std::to_string(48 * kKiB) + " bytes in use"), std::string::npos)
        << message;
    EXPECT_NE(message.find(std::to_string(64 * kKiB)), std::string::npos) << message;
  }
  EXPECT_LE(ls.highWater(), ls.capacity());
  EXPECT_EQ(ls.used(), 48 * kKiB);  // the failed allocation took nothing
}

TEST(LocalStore, HighWaterSpansJobsAndNeverExceedsCapacity) {
  LocalStore ls(LocalStoreConfig{64 * kKiB, 8 * kKiB});
  ls.allocate("big", 40 * kKiB);
  ls.reset();
  EXPECT_EQ(ls.used(), 8 * kKiB);
  ls.allocate("small", 1 * kKiB);
  EXPECT_EQ(ls.highWater(), 48 * kKiB);
  ls.reset();
  for (int i = 0;; ++i) {
    try {
      ls.allocate("chunk " + std::to_string(i), 3000);
    } catch (const LocalStoreOverflow&) {
      break;
    }
    ASSERT_LE(ls.used(), ls.capacity());
  }
  EXPECT_LE(ls.highWater(), ls.capacity());
  EXPECT_GT(ls.highWater(), ls.capacity() - 3024);
}

TEST(LocalStore, HugeRequestsDoNotWrapAround) {
  LocalStore ls;
  EXPECT_THROW(ls.allocate("huge", static_cast<std::size_t>(-1) - 100), LocalStoreOverflow);
  EXPECT_EQ(ls.used(), ls.reserve());
}

TEST(LocalStore, ReserveLargerThanStoreIsRefused) {
  EXPECT_THROW(LocalStore(LocalStoreConfig{16 * kKiB, 32 * kKiB}), LocalStoreOverflow);
}

TEST(LocalStore, TypedSpansAreCheckedAgainstTheBuffer) {
  LocalStore ls;
  const LsBuffer floats = ls.allocate("floats", 64);
  auto view = ls.span<float>(floats);
  EXPECT_EQ(view.size(), 16u);
  view[3] = 2.5f;
  EXPECT_EQ(ls.span<const float>(floats)[3], 2.5f);

  const LsBuffer odd = ls.allocate("odd", 6);
  EXPECT_THROW(ls.span<float>(odd), std::invalid_argument);

  const LsBuffer forged{ls.used(), 16, "forged"};
  EXPECT_THROW(ls.span<float>(forged), std::out_of_range);
  const LsBuffer inReserve{0, 16, "reserve"};
  EXPECT_THROW(ls.span<float>(inReserve), std::out_of_range);

  ls.reset();
  EXPECT_THROW(ls.span<float>(floats), std::out_of_range);  // freed by the reset
}

TEST(LocalStore, OnlySixteenOr128ByteAlignment) {
  LocalStore ls;
  EXPECT_THROW(ls.allocate("x", 16, 8), std::invalid_argument);
  EXPECT_THROW(ls.allocate("x", 16, 64), std::invalid_argument);
}

TEST(LocalStore, ReleaseFreesWhatWasAllocatedAfterTheMarkAndKeepsTheHighWater) {
  LocalStore ls(LocalStoreConfig{4096, 1024});
  const LsBuffer kept = ls.allocate("kept", 512);
  const std::uint32_t mark = ls.used();
  const LsBuffer scratch = ls.allocate("scratch", 2048);
  EXPECT_THROW(ls.allocate("too much", 1024), LocalStoreOverflow);
  ls.release(mark);
  EXPECT_EQ(ls.used(), mark);
  EXPECT_EQ(ls.highWater(), 1024u + 512u + 2048u);
  EXPECT_THROW((void)ls.span<std::byte>(scratch), std::out_of_range);
  EXPECT_NO_THROW((void)ls.span<std::byte>(kept));
  EXPECT_NO_THROW(ls.allocate("fits again", 2048));
  EXPECT_THROW(ls.release(ls.used() + 16), std::invalid_argument);
  EXPECT_THROW(ls.release(512), std::invalid_argument);  // inside the reserve
}

}  // namespace
}  // namespace aof::spu
