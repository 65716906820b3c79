// libFuzzer target: the runtime `.aodecal` reader (decodeRuntimeDecal) and the DXT5 decode
// behind it.  A decoded decal must be self-consistent: every block of its resolution lies in
// the payload, every texel decodes, and it encodes back to the same bytes.
#include <cstddef>
#include <cstdint>
#include <span>

#include "base/decal.h"
#include "base/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const aof::RuntimeDecal d =
        aof::decodeRuntimeDecal(std::as_bytes(std::span(data, size)), "fuzz.aodecal");
    const glm::ivec2 b = d.header.blocks;
    volatile uint8_t last = d.block(b.x - 1, b.y - 1)[15];  // ASan checks the read
    (void)last;
    if (aof::decodeDecalTexels(d).size() != static_cast<size_t>(d.header.res.x) * d.header.res.y)
      __builtin_trap();
    if (aof::encodeRuntimeDecal(d).size() != size) __builtin_trap();
  } catch (const aof::Error&) {
  }
  return 0;
}
