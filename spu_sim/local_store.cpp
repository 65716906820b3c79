#include "spu_sim/local_store.h"

#include <algorithm>
#include <sstream>

namespace aof::spu {

LocalStore::LocalStore(LocalStoreConfig config)
    : capacity_(config.capacityBytes),
      reserve_(config.codeAndStackReserveBytes),
      used_(config.codeAndStackReserveBytes),
      top_(config.capacityBytes),
      highWater_(config.codeAndStackReserveBytes),
      jobHighWater_(config.codeAndStackReserveBytes) {
  if (capacity_ == 0 || capacity_ % sizeof(Line) != 0) {
    throw std::invalid_argument(
        "local store capacity must be a positive multiple of 128 bytes, got " +
        std::to_string(capacity_));
  }
  if (reserve_ > capacity_) {
    std::ostringstream message;
    message << "local store overflow: code-and-stack reserve of " << reserve_
            << " bytes exceeds the capacity of " << capacity_ << " bytes";
    throw LocalStoreOverflow(message.str());
  }
  storage_ = std::make_unique<Line[]>(capacity_ / sizeof(Line));
}

namespace {

void checkAlignment(const std::string& name, std::size_t align) {
  if (align != 16 && align != 128) {
    throw std::invalid_argument("local store buffer '" + name +
                                "': alignment must be 16 or 128, got " + std::to_string(align));
  }
}

}  // namespace

void LocalStore::noteUse() {
  highWater_ = std::max(highWater_, used());
  jobHighWater_ = std::max(jobHighWater_, used());
}

std::string LocalStore::overflowMessage(const std::string& name, std::size_t bytes,
                                        std::size_t align) const {
  std::ostringstream message;
  message << "local store overflow: buffer '" << name << "' of " << bytes << " bytes (align "
          << align << ") does not fit: " << used() << " bytes in use (including the " << reserve_
          << "-byte code-and-stack reserve) of a capacity of " << capacity_ << " bytes";
  return message.str();
}

LsBuffer LocalStore::allocate(std::string name, std::size_t bytes, std::size_t align) {
  checkAlignment(name, align);
  const std::uint64_t start = (std::uint64_t{used_} + align - 1) / align * align;
  if (start > top_ || bytes > top_ - start)
    throw LocalStoreOverflow(overflowMessage(name, bytes, align));
  used_ = static_cast<std::uint32_t>(start + bytes);
  noteUse();
  return LsBuffer{static_cast<std::uint32_t>(start), static_cast<std::uint32_t>(bytes),
                  std::move(name)};
}

LsBuffer LocalStore::allocateTop(std::string name, std::size_t bytes, std::size_t align) {
  checkAlignment(name, align);
  if (bytes > top_ || (top_ - bytes) / align * align < used_)
    throw LocalStoreOverflow(overflowMessage(name, bytes, align));
  top_ = static_cast<std::uint32_t>((top_ - bytes) / align * align);
  noteUse();
  return LsBuffer{top_, static_cast<std::uint32_t>(bytes), std::move(name)};
}

void LocalStore::reset() {
  used_ = reserve_;
  top_ = capacity_;
  jobHighWater_ = reserve_;
}

void LocalStore::release(std::uint32_t mark) {
  if (mark < reserve_ || mark > used_)
    throw std::invalid_argument("local store release to " + std::to_string(mark) + " outside [" +
                                std::to_string(reserve_) + ", " + std::to_string(used_) + "]");
  used_ = mark;
}

bool LocalStore::holds(const LsBuffer& buffer) const {
  const std::uint64_t end = std::uint64_t{buffer.lsAddress} + buffer.size;
  return (buffer.lsAddress >= reserve_ && end <= used_) ||
         (buffer.lsAddress >= top_ && end <= capacity_);
}

void LocalStore::checkTypedView(const LsBuffer& buffer, std::size_t elementSize,
                                std::size_t elementAlign) const {
  if (!holds(buffer)) {
    std::ostringstream message;
    message << "local store buffer '" << buffer.name << "' [" << buffer.lsAddress << ", "
            << std::uint64_t{buffer.lsAddress} + buffer.size
            << ") is not allocated in the current job (in use: [" << reserve_ << ", " << used_
            << ") and [" << top_ << ", " << capacity_ << "))";
    throw std::out_of_range(message.str());
  }
  if (buffer.size % elementSize != 0 || buffer.lsAddress % elementAlign != 0) {
    std::ostringstream message;
    message << "local store buffer '" << buffer.name << "' of " << buffer.size
            << " bytes is not a whole, aligned array of " << elementSize << "-byte elements";
    throw std::invalid_argument(message.str());
  }
}

std::span<std::byte> LocalStore::bytesAt(std::uint32_t lsAddress, std::uint32_t size) {
  if (std::uint64_t{lsAddress} + size > capacity_) {
    throw std::out_of_range("local store range [" + std::to_string(lsAddress) + ", +" +
                            std::to_string(size) + ") lies outside the local store");
  }
  return {base() + lsAddress, size};
}

}  // namespace aof::spu
