// PNG images for the report: grey AO and a colour heat map of absolute error.
#pragma once

#include <filesystem>

#include "base/gbuffer.h"

namespace aof::report {

// |a - b| mapped 0 -> black, `scale` and above -> white through purple, red and yellow
// (an inferno-like ramp); pixels invalid in either image are mid grey.
void writeErrorHeatmap(const AoImage& a, const AoImage& b, double scale,
                       const std::filesystem::path& png);

}  // namespace aof::report
