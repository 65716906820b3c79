#include "measure/compare.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "base/error.h"

namespace aof::measure {
namespace {

std::string sizeText(const AoImage& image) {
  return std::to_string(image.width) + "x" + std::to_string(image.height);
}

void checkConsistent(const AoImage& image, const std::string& name) {
  const size_t n = static_cast<size_t>(std::max(image.width, 0)) * std::max(image.height, 0);
  if (image.ao.size() != n || (!image.valid.empty() && image.valid.size() != n))
    throw Error(name + ": channel sizes do not match its " + sizeText(image) + " image");
}

// An image without a valid channel counts as valid everywhere, as AoImage::read does.
bool isValid(const AoImage& image, size_t i) {
  return (image.valid.empty() || image.valid[i] > 0.5f) && std::isfinite(image.ao[i]);
}

}  // namespace

ImageStats compare(const AoImage& a, const AoImage& b, const CompareOptions& options) {
  if (a.width != b.width || a.height != b.height)
    throw Error("cannot compare images of different sizes: " + options.nameA + " is " +
                sizeText(a) + ", " + options.nameB + " is " + sizeText(b));
  checkConsistent(a, options.nameA);
  checkConsistent(b, options.nameB);

  std::vector<double> absErrors;
  double sum = 0.0, sumAbs = 0.0, sumSquares = 0.0;
  for (size_t i = 0; i < a.ao.size(); ++i) {
    if (!isValid(a, i) || !isValid(b, i)) continue;
    if (options.occludedBelow &&
        !(a.ao[i] < *options.occludedBelow || b.ao[i] < *options.occludedBelow))
      continue;
    const double e = static_cast<double>(a.ao[i]) - static_cast<double>(b.ao[i]);
    sum += e;
    sumAbs += std::abs(e);
    sumSquares += e * e;
    absErrors.push_back(std::abs(e));
  }

  ImageStats s;
  s.count = absErrors.size();
  if (s.count == 0) return s;
  const auto n = static_cast<double>(s.count);
  s.mae = sumAbs / n;
  s.rmse = std::sqrt(sumSquares / n);
  s.bias = sum / n;
  const size_t rank = (99 * s.count + 99) / 100;  // ceil(0.99 n), 1-based
  std::nth_element(absErrors.begin(), absErrors.begin() + static_cast<ptrdiff_t>(rank - 1),
                   absErrors.end());
  s.p99 = absErrors[rank - 1];
  s.max = *std::max_element(absErrors.begin(), absErrors.end());
  return s;
}

}  // namespace aof::measure
