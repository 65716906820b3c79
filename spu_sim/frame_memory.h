// The frame in the SPUs' main memory, laid out as a PS3 renderer would have it after copying
// the G-buffer out of video memory (docs/spu-engine.md, "Main memory"): the G-buffer planes
// with rows padded to 128 bytes, the AO bytes the jobs write, every field's RGBA8 texture,
// and the field table of the fields that can touch the view.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "apply/apply_settings.h"
#include "apply/field_set.h"
#include "base/gbuffer.h"
#include "spu_sim/main_memory.h"
#include "spu_sim/receiver_classes.h"
#include "spu_sim/tile_job.h"

namespace aof::spu {

struct FrameMemory {
  MainMemory memory;
  FrameLayout layout;
  std::vector<Ea> textureEa;      // per FieldSet field (every field is in memory)
  std::vector<int> tableEntryOf;  // per FieldSet field: its table entry, or -1 (off screen)
  std::vector<int> fieldOfEntry;  // per table entry: the FieldSet field
  std::vector<std::string> entryNames;
  ReceiverClasses classes;  // over the table entries
};

// Throws aof::Error for a field that is not RGBA8 and std::invalid_argument for a bad tile.
std::unique_ptr<FrameMemory> layOutFrame(const GBuffer& gbuffer, const apply::FieldSet& fields,
                                         const apply::ApplySettings& settings, std::uint32_t tile);

// The cull record of a box given by its 8 camera-space corners: the corners, and the screen
// rectangle of the pixels whose centre rays can meet it (the whole screen when a corner lies
// behind the eye).  Fields and decals alike.
FieldCullRecord screenCullRecord(const std::array<glm::dvec3, 8>& cameraCorners,
                                 const FrameLayout& layout);

// Camera-space bounds culling at prepare: false when the field's box cannot touch any
// pixel's view ray in front of the eye.
bool fieldCanTouchView(const apply::FieldInstance& field, const Camera& camera);

}  // namespace aof::spu
