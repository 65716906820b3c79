// The PPU's part of the decals on spu (docs/spu-engine.md, "Decals"): which decals can touch
// the view, their DXT5 blocks in main memory, the decal table, and the tiles' binning.
#pragma once

#include <vector>

#include "apply/apply_settings.h"
#include "apply/field_set.h"
#include "base/camera.h"

namespace aof::spu {

struct FrameMemory;

// The FieldSet decals whose region can touch a pixel's view ray in front of the eye, in order.
std::vector<int> decalsInView(const apply::FieldSet& fields, const Camera& camera);

// Puts the blocks of every decal of `decalOfEntry` and the decal table into frame.memory and
// fills frame.layout.decals (tile binning included). The decals' own objects are the
// receiver classes frame.classes.ownRange[firstRange + entry]. Throws aof::Error for a decal
// that is not in its runtime DXT5 form.
void layOutDecals(FrameMemory& frame, const apply::FieldSet& fields,
                  const std::vector<int>& decalOfEntry, std::size_t firstRange,
                  const Camera& camera, const apply::ApplySettings& settings);

}  // namespace aof::spu
