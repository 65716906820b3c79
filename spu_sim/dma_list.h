// Building MFC DMA lists: the list form's effective addresses are a 64-bit base (the high
// word, shared by the list) plus each element's low word; elements hold at most 16 KiB.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "spu_sim/dma.h"
#include "spu_sim/local_store.h"

namespace aof::spu {

inline std::uint32_t ceilDiv(std::uint32_t v, std::uint32_t d) {
  return (v + d - 1) / d;
}

inline Ea highWord(Ea ea) {
  return ea & 0xFFFF'FFFF'0000'0000ull;
}
inline std::uint32_t lowWord(Ea ea) {
  return static_cast<std::uint32_t>(ea);
}

// Contiguous [ea, ea + bytes) (quadword aligned, a multiple of 16) in elements of <= 16 KiB.
inline void appendChunks(std::vector<DmaListElement>& out, Ea ea, std::uint32_t bytes) {
  for (std::uint32_t done = 0; done < bytes;) {
    const std::uint32_t size = std::min(bytes - done, kMaxDmaTransferBytes);
    out.push_back({size, lowWord(ea + done)});
    done += size;
  }
}

// Elements covering [ea, ea + bytes) for a local-store range at the same address mod 16:
// 1-, 2-, 4- and 8-byte pieces up to the first quadword boundary, quadwords in pieces of at
// most 16 KiB, pieces after the last boundary.
inline void appendAlignedPieces(std::vector<DmaListElement>& out, Ea ea, std::uint32_t bytes) {
  auto smallPiece = [&](std::uint32_t limit) {
    for (std::uint32_t size : {8u, 4u, 2u, 1u})
      if (size <= limit && ea % size == 0) return size;
    return 1u;
  };
  while (bytes > 0 && ea % 16 != 0) {
    const std::uint32_t size = smallPiece(std::min<std::uint32_t>(bytes, 16 - ea % 16));
    out.push_back({size, lowWord(ea)});
    ea += size;
    bytes -= size;
  }
  const std::uint32_t body = bytes / 16 * 16;
  appendChunks(out, ea, body);
  ea += body;
  bytes -= body;
  while (bytes > 0) {
    const std::uint32_t size = smallPiece(bytes);
    out.push_back({size, lowWord(ea)});
    ea += size;
    bytes -= size;
  }
}

// Copies a list into its local-store buffer (where the MFC reads lists from), from element
// firstElement on, and returns it there.
inline std::span<const DmaListElement> placeList(LocalStore& ls, const LsBuffer& buffer,
                                                 std::uint32_t firstElement,
                                                 const std::vector<DmaListElement>& list) {
  const std::span<DmaListElement> all = ls.span<DmaListElement>(buffer);
  std::copy(list.begin(), list.end(), all.begin() + firstElement);
  return all.subspan(firstElement, list.size());
}

}  // namespace aof::spu
