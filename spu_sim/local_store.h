// The SPU's local store: one flat byte array holding code, stack and data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace aof::spu {

inline constexpr std::uint32_t kKiB = 1024;
inline constexpr std::uint32_t kDefaultLocalStoreBytes = 256 * kKiB;
inline constexpr std::uint32_t kDefaultCodeAndStackReserveBytes = 32 * kKiB;

// A named range of local store, handed out by LocalStore::allocate.
struct LsBuffer {
  std::uint32_t lsAddress = 0;
  std::uint32_t size = 0;
  std::string name;
};

// Thrown when the reserve plus the allocations would not fit in the local store.
class LocalStoreOverflow : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LocalStoreConfig {
  std::uint32_t capacityBytes = kDefaultLocalStoreBytes;  // --ls-kib
  std::uint32_t codeAndStackReserveBytes = kDefaultCodeAndStackReserveBytes;
};

// A real byte buffer standing for one SPU's local store, with a double-ended stack for the
// job's buffers: allocate() from the bottom (above the code-and-stack reserve), allocateTop()
// from the top down, for what outlives the scratch of one tile of a job.
class LocalStore {
 public:
  explicit LocalStore(LocalStoreConfig config = {});
  LocalStore(const LocalStore&) = delete;
  LocalStore& operator=(const LocalStore&) = delete;

  // Bump-allocates `bytes` at an `align` (16 or 128) boundary; throws LocalStoreOverflow.
  LsBuffer allocate(std::string name, std::size_t bytes, std::size_t align = 16);

  // Allocates from the top of the store down; the same rules and overflow as allocate().
  LsBuffer allocateTop(std::string name, std::size_t bytes, std::size_t align = 16);

  // Frees every allocation (start of a job); the reserve stays.
  void reset();
  // The bottom stack's end, for release().
  std::uint32_t mark() const { return used_; }
  // Frees the bottom allocations made after mark() returned `mark` (a pass's scratch buffers,
  // as a stack); the high-water marks keep them. The top allocations stay.
  void release(std::uint32_t mark);

  std::uint32_t capacity() const { return capacity_; }
  std::uint32_t reserve() const { return reserve_; }
  // Bytes in use now, the reserve and both stacks included.
  std::uint32_t used() const { return used_ + (capacity_ - top_); }
  // Most bytes ever in use since construction, the reserve included.
  std::uint32_t highWater() const { return highWater_; }
  // Most bytes in use since the last reset() (the current job's high-water mark).
  std::uint32_t jobHighWater() const { return jobHighWater_; }

  // True when `buffer` lies inside the allocations of the current job.
  bool holds(const LsBuffer& buffer) const;

  // The buffer's bytes as T; throws std::out_of_range for a buffer this job did not
  // allocate, std::invalid_argument when its size is not a whole number of T.
  template <class T>
  std::span<T> span(const LsBuffer& buffer) {
    static_assert(std::is_trivially_copyable_v<std::remove_const_t<T>>);
    checkTypedView(buffer, sizeof(T), alignof(T));
    return {reinterpret_cast<T*>(base() + buffer.lsAddress), buffer.size / sizeof(T)};
  }
  template <class T>
  std::span<const T> span(const LsBuffer& buffer) const {
    static_assert(std::is_trivially_copyable_v<std::remove_const_t<T>>);
    checkTypedView(buffer, sizeof(T), alignof(T));
    return {reinterpret_cast<const T*>(base() + buffer.lsAddress), buffer.size / sizeof(T)};
  }

 private:
  friend class Mfc;  // the DMA engine is the one other way bytes enter or leave
  std::span<std::byte> bytesAt(std::uint32_t lsAddress, std::uint32_t size);

  struct alignas(128) Line {
    std::byte bytes[128];
  };
  std::byte* base() { return reinterpret_cast<std::byte*>(storage_.get()); }
  const std::byte* base() const { return reinterpret_cast<const std::byte*>(storage_.get()); }
  void checkTypedView(const LsBuffer& buffer, std::size_t elementSize,
                      std::size_t elementAlign) const;

  std::uint32_t capacity_;
  std::uint32_t reserve_;
  void noteUse();
  std::string overflowMessage(const std::string& name, std::size_t bytes, std::size_t align) const;

  std::uint32_t used_;  // end of the bottom stack
  std::uint32_t top_;   // start of the top stack
  std::uint32_t highWater_;
  std::uint32_t jobHighWater_;
  std::unique_ptr<Line[]> storage_;
};

}  // namespace aof::spu
