// Statistics of the difference of two AO images (e.g. an engine's output against the
// ray-traced truth), over the pixels both call valid.
#pragma once

#include <cstddef>
#include <limits>
#include <optional>
#include <string>

#include "base/gbuffer.h"

namespace aof::measure {

struct CompareOptions {
  // Keep only pixels where either image's AO is below this (e.g. 0.999: the occluded ones),
  // so that large unoccluded areas do not dilute the averages.
  std::optional<double> occludedBelow;
  std::string nameA = "A", nameB = "B";  // how errors name the two images (file names)
};

// Over the n compared pixels, with e = a - b: mae = mean |e|, rmse = sqrt(mean e^2),
// bias = mean e, p99 = the nearest-rank 99th percentile of |e| (the ceil(0.99 n)-th
// smallest), max = max |e|.  With n = 0 every statistic is NaN.
struct ImageStats {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double mae = kNaN, rmse = kNaN, bias = kNaN, p99 = kNaN, max = kNaN;
  size_t count = 0;
};

// A pixel is compared when valid > 0.5 in both images and both AO values are finite.
// Throws aof::Error when the sizes differ (naming both) or an image is inconsistent.
ImageStats compare(const AoImage& a, const AoImage& b, const CompareOptions& options = {});

}  // namespace aof::measure
