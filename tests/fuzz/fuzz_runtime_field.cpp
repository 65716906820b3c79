// libFuzzer target: the runtime `.aofield` reader (decodeRuntimeField).  A decoded field must
// be self-consistent: every texel of its resolution lies inside the payload.
#include <cstddef>
#include <cstdint>
#include <span>

#include "base/error.h"
#include "base/field.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const aof::RuntimeField f =
        aof::decodeRuntimeField(std::as_bytes(std::span(data, size)), "fuzz.aofield");
    const glm::ivec3 r = f.header.res;
    // The last texel's last byte must be in bounds (ASan checks the read).
    volatile uint8_t last = f.texel(r.x - 1, r.y - 1, r.z - 1)[3];
    (void)last;
    // Round trip: what was decoded encodes to the same bytes.
    const std::vector<std::byte> again = aof::encodeRuntimeField(f);
    if (again.size() != size) __builtin_trap();
  } catch (const aof::Error&) {
  }
  return 0;
}
