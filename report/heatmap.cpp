#include "report/heatmap.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <stb/stb_image_write.h>

#include "base/atomic_file.h"
#include "base/error.h"

namespace aof::report {

void writeErrorHeatmap(const AoImage& a, const AoImage& b, double scale,
                       const std::filesystem::path& png) {
  static constexpr std::array<std::array<double, 3>, 5> kRamp = {
      {{0, 0, 4}, {87, 16, 110}, {188, 55, 84}, {249, 142, 9}, {252, 255, 164}}};
  std::vector<unsigned char> rgb(static_cast<size_t>(a.width) * a.height * 3, 128);
  for (size_t i = 0; i < a.ao.size(); ++i) {
    if (a.valid[i] < 0.5f || b.valid[i] < 0.5f) continue;
    const double t = std::clamp(std::abs(a.ao[i] - b.ao[i]) / scale, 0.0, 1.0) * (kRamp.size() - 1);
    const size_t k = std::min(static_cast<size_t>(t), kRamp.size() - 2);
    const double f = t - k;
    for (int c = 0; c < 3; ++c)
      rgb[i * 3 + c] =
          static_cast<unsigned char>(std::lround(kRamp[k][c] * (1 - f) + kRamp[k + 1][c] * f));
  }
  std::vector<std::byte> out;
  auto append = [](void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<std::byte>*>(ctx);
    v->insert(v->end(), static_cast<std::byte*>(data), static_cast<std::byte*>(data) + size);
  };
  if (!stbi_write_png_to_func(append, &out, a.width, a.height, 3, rgb.data(), a.width * 3))
    throw Error(png.string() + ": cannot encode PNG");
  writeFileAtomically(png, out);
}

}  // namespace aof::report
