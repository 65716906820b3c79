#include "spu_sim/simd_native.h"

#include <string>

namespace aof::spu::simd_detail {

void throwQuadwordAccess(const char* what, std::size_t byteOffset, std::size_t spanBytes,
                         std::size_t addressLow4) {
  std::string message = std::string("local store ") + what + " at byte offset " +
                        std::to_string(byteOffset) + " of a " + std::to_string(spanBytes) +
                        "-byte span: ";
  if (addressLow4 != 0) {
    message += "misaligned (address low bits " + std::to_string(addressLow4) + ")";
  } else {
    message += "out of range";
  }
  throw QuadwordAccessError(message);
}

void throwLane(int lane) {
  throw std::out_of_range("SIMD lane " + std::to_string(lane) + " is not in 0..3");
}

}  // namespace aof::spu::simd_detail
