// libFuzzer target: the lossless field EXR reader (readFieldExr, OpenEXR underneath).
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "base/error.h"
#include "base/field.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = aof::fuzz::writeTemp("field", data, size);
  try {
    const aof::FieldVolume f = aof::readFieldExr(path);
    if (f.voxels.size() != f.voxelCount()) __builtin_trap();
    for (const glm::vec4& v : f.voxels)  // the reader promises finite values and A in [0, 1]
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z) ||
          !(v.w >= 0 && v.w <= 1))
        __builtin_trap();
  } catch (const aof::Error&) {
  }
  return 0;
}
