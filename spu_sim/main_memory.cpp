#include "spu_sim/main_memory.h"

#include <algorithm>
#include <bit>
#include <sstream>
#include <stdexcept>

namespace aof::spu {
namespace {

std::string hex(std::uint64_t value) {
  std::ostringstream out;
  out << "0x" << std::hex << value;
  return out.str();
}

}  // namespace

Ea MainMemory::place(std::size_t bytes, std::size_t align) const {
  if (align < 128 || !std::has_single_bit(align)) {
    throw std::invalid_argument(
        "main memory: region alignment must be a power of two >= 128, got " +
        std::to_string(align));
  }
  Ea next = kFirstRegionEa;
  if (!regions_.empty()) {
    const Region& last = regions_.back();
    next = last.base + last.bytes.size() + kGuardBytes;
  }
  const Ea base = (next + align - 1) / align * align;
  if (base + bytes < base) throw std::length_error("main memory: EA space exhausted");
  return base;
}

Ea MainMemory::map(std::string name, std::span<std::byte> hostBytes) {
  const Ea base = place(hostBytes.size(), 128);
  regions_.push_back(Region{std::move(name), base, hostBytes, nullptr});
  return base;
}

Ea MainMemory::allocate(std::string name, std::size_t bytes, std::size_t align) {
  const Ea base = place(bytes, align);
  auto owned = std::make_unique<std::byte[]>(bytes);
  const std::span<std::byte> view{owned.get(), bytes};
  regions_.push_back(Region{std::move(name), base, view, std::move(owned)});
  return base;
}

const MainMemory::Region* MainMemory::regionContaining(Ea ea) const {
  auto after = std::upper_bound(regions_.begin(), regions_.end(), ea,
                                [](Ea value, const Region& region) { return value < region.base; });
  if (after == regions_.begin()) return nullptr;
  const Region& region = *std::prev(after);
  return ea < region.base + region.bytes.size() ? &region : nullptr;
}

std::span<std::byte> MainMemory::hostBytes(Ea regionBase) {
  for (const Region& region : regions_) {
    if (region.base == regionBase) return region.bytes;
  }
  throw std::out_of_range("main memory: no region starts at EA " + hex(regionBase));
}

std::optional<std::span<std::byte>> MainMemory::translate(Ea ea, std::uint64_t size) const {
  const Region* region = regionContaining(ea);
  if (region == nullptr || size > region->base + region->bytes.size() - ea) return std::nullopt;
  return region->bytes.subspan(ea - region->base, size);
}

std::string MainMemory::describe(Ea ea, std::uint64_t size) const {
  std::ostringstream out;
  out << "EA range [" << hex(ea) << ", " << hex(ea + size) << ")";
  const Region* region = regionContaining(ea);
  if (region == nullptr) {
    out << " starts in no main-memory region";
  } else {
    out << " starts in region '" << region->name << "' [" << hex(region->base) << ", "
        << hex(region->base + region->bytes.size()) << ")";
    if (size > region->base + region->bytes.size() - ea) out << " but runs past its end";
  }
  return out.str();
}

}  // namespace aof::spu
