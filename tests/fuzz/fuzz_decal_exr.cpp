// libFuzzer target: the lossless decal EXR reader (readDecalExr, OpenEXR underneath).
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "base/decal.h"
#include "base/error.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = aof::fuzz::writeTemp("decal", data, size);
  try {
    const aof::DecalImage d = aof::readDecalExr(path);
    if (d.layers.size() != d.texelCount()) __builtin_trap();
    for (const glm::vec4& t : d.layers)  // the reader promises layers in [0, 1]
      for (int k = 0; k < 4; ++k)
        if (!(t[k] >= 0 && t[k] <= 1)) __builtin_trap();
  } catch (const aof::Error&) {
  }
  return 0;
}
