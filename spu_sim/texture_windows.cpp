#include "spu_sim/texture_windows.h"

#include <algorithm>
#include <array>
#include <sstream>

#include "spu_sim/dma_list.h"
#include "spu_sim/local_store.h"

namespace aof::spu {

std::vector<TextureWindow> planTextureWindows(const FieldEvalRecord& field,
                                              const TouchedVoxels& touched,
                                              std::uint32_t budgetBytes, const std::string& name) {
  const std::uint32_t row = field.rowPitch, slice = field.slicePitch;
  const std::uint32_t ny = touched.y1 - touched.y0 + 1, nz = touched.z1 - touched.z0 + 1;
  auto elements = [&](std::uint32_t wy, std::uint32_t wz) {
    return wy == field.res[1] ? ceilDiv(wz * slice, kMaxDmaTransferBytes)
                              : wz * ceilDiv(wy * row, kMaxDmaTransferBytes);
  };
  std::uint32_t wy = ny;
  std::uint32_t wz = std::min(nz, budgetBytes / (ny * row));
  while (wz > 0 && elements(wy, wz) > kMaxTextureListElements) --wz;
  const std::uint32_t minZ = std::min(2u, nz), minY = std::min(2u, ny);
  if (wz < minZ) {
    wz = minZ;
    wy = std::min(ny, budgetBytes / (wz * row));
    while (wy > 0 && elements(wy, wz) > kMaxTextureListElements) --wy;
    if (wy < minY) {
      std::ostringstream message;
      message << "local store overflow: field '" << name << "' needs " << minY * minZ * row
              << " bytes for a window of " << minY << " rows by " << minZ << " slices, and only "
              << budgetBytes << " bytes are left for a texture slot";
      throw LocalStoreOverflow(message.str());
    }
  }
  // Consecutive windows share their boundary row/slice; each owns the pixels whose lower
  // corner lies before its last one (the final window owns up to the end).
  auto spans = [](std::uint32_t lo, std::uint32_t hi, std::uint32_t size) {
    std::vector<std::array<std::uint32_t, 4>> out;  // first, last, ownFirst, ownLast
    for (std::uint32_t s = lo;;) {
      const std::uint32_t e = std::min(s + size - 1, hi);
      out.push_back({s, e, s, e == hi ? hi : e - 1});
      if (e == hi) break;
      s = e;
    }
    return out;
  };
  std::vector<TextureWindow> windows;
  for (const auto& z : spans(touched.z0, touched.z1, wz))
    for (const auto& y : spans(touched.y0, touched.y1, wy)) {
      TextureWindow w;
      w.z0 = z[0];
      w.z1 = z[1];
      w.ownZ0 = z[2];
      w.ownZ1 = z[3];
      w.y0 = y[0];
      w.y1 = y[1];
      w.ownY0 = y[2];
      w.ownY1 = y[3];
      w.sliceBytes = (w.y1 - w.y0 + 1) * row;
      windows.push_back(w);
    }
  return windows;
}

std::vector<DmaListElement> textureWindowElements(const FieldEvalRecord& field,
                                                  const TextureWindow& w, Ea textureEa) {
  std::vector<DmaListElement> out;
  if (w.y0 == 0 && w.y1 + 1 == field.res[1]) {
    appendChunks(out, textureEa + Ea{w.z0} * field.slicePitch, w.bytes());
  } else {
    for (std::uint32_t z = w.z0; z <= w.z1; ++z)
      appendChunks(out, textureEa + Ea{z} * field.slicePitch + Ea{w.y0} * field.rowPitch,
                   w.sliceBytes);
  }
  return out;
}

}  // namespace aof::spu
