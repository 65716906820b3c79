// Streaming a field's texture through a local-store slot (docs/spu-engine.md, "Streaming"):
// the windows of voxel rows and slices that cover what a tile's receivers touch, and the DMA
// list elements that bring each one in.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "spu_sim/dma.h"
#include "spu_sim/field_table.h"
#include "spu_sim/tile_kernels.h"

namespace aof::spu {

inline constexpr std::uint32_t kMaxTextureListElements = 64;  // per texture piece

// Windows covering the touched part of a texture, each at most budgetBytes and at most
// kMaxTextureListElements DMA list elements. Throws LocalStoreOverflow when not even a
// window of two rows by two slices fits.
std::vector<TextureWindow> planTextureWindows(const FieldEvalRecord& field,
                                              const TouchedVoxels& touched,
                                              std::uint32_t budgetBytes, const std::string& name);

// The DMA list elements that bring window w of a texture at textureEa into the local store.
std::vector<DmaListElement> textureWindowElements(const FieldEvalRecord& field,
                                                  const TextureWindow& w, Ea textureEa);

}  // namespace aof::spu
