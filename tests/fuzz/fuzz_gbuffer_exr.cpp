// libFuzzer target: the G-buffer reader and the AO-image reader (both OpenEXR files).  One
// input goes through both: they share the format family and most of the header handling.
#include <cstddef>
#include <cstdint>

#include "base/error.h"
#include "base/gbuffer.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = aof::fuzz::writeTemp("gbuffer", data, size);
  try {
    const aof::GBuffer g = aof::GBuffer::read(path);
    if (g.depth.size() != g.pixels() || g.normal.size() != g.pixels() ||
        g.objectId.size() != g.pixels())
      __builtin_trap();
    if (g.pixels() > 0) (void)g.worldPoint(g.width() - 1, g.height() - 1);
  } catch (const aof::Error&) {
  }
  try {
    const aof::AoImage a = aof::AoImage::read(path);
    const size_t n = static_cast<size_t>(a.width) * a.height;
    if (a.ao.size() != n || a.valid.size() != n) __builtin_trap();
  } catch (const aof::Error&) {
  }
  return 0;
}
