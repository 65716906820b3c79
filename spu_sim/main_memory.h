// The simulated effective-address (EA) space the SPUs reach through their MFCs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace aof::spu {

// A 64-bit effective address, as the MFC sees main memory.
using Ea = std::uint64_t;

// Host-registered regions laid out at 128-byte-aligned, non-overlapping EAs from
// kFirstRegionEa, with an unmapped guard gap between neighbours so that running off the
// end of one region is a bus error rather than a silent hit in the next.
// Only the Mfc translates EAs to bytes; kernels never see this class.
// Not thread-safe against map/allocate; transfers from several host threads are fine.
class MainMemory {
 public:
  static constexpr Ea kFirstRegionEa = 0x10000;
  static constexpr Ea kGuardBytes = 4096;

  MainMemory() = default;
  MainMemory(const MainMemory&) = delete;
  MainMemory& operator=(const MainMemory&) = delete;

  // Registers host bytes the caller keeps alive at least as long as this object.
  Ea map(std::string name, std::span<std::byte> hostBytes);
  // Registers a zero-filled region this object owns; `align` is a power of two >= 128.
  Ea allocate(std::string name, std::size_t bytes, std::size_t align = 128);

  // Host-side view of the region starting at `regionBase` (to fill inputs, read results).
  std::span<std::byte> hostBytes(Ea regionBase);
  template <class T>
  std::span<T> hostSpan(Ea regionBase) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::span<std::byte> bytes = hostBytes(regionBase);
    return {reinterpret_cast<T*>(bytes.data()), bytes.size() / sizeof(T)};
  }

  // Where [ea, ea + size) falls, in words, for error messages.
  std::string describe(Ea ea, std::uint64_t size) const;

 private:
  friend class Mfc;
  // The bytes of [ea, ea + size) when the range lies inside one region.
  std::optional<std::span<std::byte>> translate(Ea ea, std::uint64_t size) const;

  struct Region {
    std::string name;
    Ea base = 0;
    std::span<std::byte> bytes;
    std::unique_ptr<std::byte[]> owned;
  };
  Ea place(std::size_t bytes, std::size_t align) const;
  const Region* regionContaining(Ea ea) const;

  std::vector<Region> regions_;
};

}  // namespace aof::spu
