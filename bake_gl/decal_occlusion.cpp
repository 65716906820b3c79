#include "bake_gl/decal_occlusion.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <thread>

#include "raytrace/ray_scene.h"

namespace aof::bake {
namespace {

// Rows of the decal on `threads` threads; each texel's result depends only on its inputs,
// so the output is the same at any thread count.
template <class RowFn>
void forEachRow(int rows, int threads, const RowFn& fn) {
  std::atomic<int> next{0};
  auto work = [&] {
    for (int y; (y = next.fetch_add(1)) < rows;) fn(y);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

// A fixed per-texel rotation of the azimuth (or ray) pattern, so that the sampling's
// structure turns into fine noise rather than rings around small features.
double texelJitter(int x, int y) {
  const double g = 0.6180339887498949 * x + 0.7548776662466927 * y;
  return g - std::floor(g);
}

// sin^2 of the elevation whose tangent is `t`.
double sin2(double t) {
  return std::isinf(t) ? 1.0 : t * t / (1.0 + t * t);
}

struct Interval {
  double lo, hi;  // tangents of the elevations
};

// The covered fraction of one azimuth: [0, grounded] joined with the floating intervals.
double azimuthOcclusion(double grounded, std::vector<Interval>& floating) {
  if (floating.empty()) return sin2(grounded);
  std::sort(floating.begin(), floating.end(),
            [](const Interval& a, const Interval& b) { return a.lo < b.lo; });
  double sum = 0.0, lo = 0.0, hi = grounded;
  for (const Interval& i : floating) {
    if (i.lo > hi) {
      sum += sin2(hi) - sin2(lo);
      lo = i.lo;
      hi = i.hi;
    } else {
      hi = std::max(hi, i.hi);
    }
  }
  return sum + sin2(hi) - sin2(lo);
}

struct Geometry {  // the decal rectangle in world units
  double lengthU, lengthV, height;
  double dx, dy;  // a height-map texel
  glm::dvec2 coveredMin, coveredMax;
};

Geometry geometryOf(const HeightField& h, const DecalFrame& f) {
  Geometry g;
  g.lengthU = glm::length(f.u);
  g.lengthV = glm::length(f.v);
  g.height = glm::length(f.n);
  g.dx = g.lengthU / h.res.x;
  g.dy = g.lengthV / h.res.y;
  g.coveredMin = glm::dvec2(std::numeric_limits<double>::infinity());
  g.coveredMax = -g.coveredMin;
  for (int y = 0; y < h.res.y; ++y)
    for (int x = 0; x < h.res.x; ++x)
      if (h.covered[h.index(x, y)]) {
        g.coveredMin = glm::min(g.coveredMin, glm::dvec2(x * g.dx, y * g.dy));
        g.coveredMax = glm::max(g.coveredMax, glm::dvec2((x + 1) * g.dx, (y + 1) * g.dy));
      }
  return g;
}

// The height-map columns that decal texel (tx, ty)'s centre lies in: one, or the two (four)
// that meet where the centre falls exactly on a boundary between them, as every centre does
// when the height map is an even multiple of the decal's resolution.  Judged from one of them,
// float rounding would pick the side and a symmetric object would bake lopsided; a layer is
// interior where inside all of them, else the mean over those it is outside of.  Found in
// integers, so no rounding enters.
struct Columns {
  int count = 0;
  size_t index[4];
};

Columns columnsAt(const HeightField& h, glm::ivec2 res, int tx, int ty) {
  auto span = [](int t, int decalRes, int heightRes, int range[2]) {
    // The centre, in height-map texels: (t + 1/2) heightRes / decalRes.
    const long num = (2L * t + 1) * heightRes, den = 2L * decalRes;
    const long q = num / den;
    range[0] = static_cast<int>(std::clamp(num % den == 0 ? q - 1 : q, 0L, heightRes - 1L));
    range[1] = static_cast<int>(std::clamp(q, 0L, heightRes - 1L));
  };
  int x[2], y[2];
  span(tx, res.x, h.res.x, x);
  span(ty, res.y, h.res.y, y);
  Columns c;
  for (int iy = y[0]; iy <= y[1]; ++iy)
    for (int ix = x[0]; ix <= x[1]; ++ix) c.index[c.count++] = h.index(ix, iy);
  return c;
}

// Marks the layers whose point lies inside the object's column `i`.
uint8_t interiorBits(const HeightField& h, size_t i) {
  uint8_t bits = 0;
  if (!h.covered[i]) return 0;
  for (int k = 0; k < kDecalLayers; ++k) {
    const double w = kDecalLayerHeight[k];
    if (h.bottom[i] <= w && w <= h.top[i]) bits |= 1u << k;
  }
  return bits;
}

// A texel's layers are interior where they are inside every column its centre lies in.
uint8_t interiorBits(const HeightField& h, const Columns& c) {
  uint8_t bits = 0xF;
  for (int j = 0; j < c.count; ++j) bits &= interiorBits(h, c.index[j]);
  return bits;
}

int stratifiedSide(int raysPerPoint) {
  return std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(raysPerPoint)))));
}

}  // namespace

int stratifiedRayCount(int raysPerPoint) {
  return stratifiedSide(raysPerPoint) * stratifiedSide(raysPerPoint);
}

DecalLayers integrateHeightField(const HeightField& h, const DecalFrame& frame, glm::ivec2 res,
                                 int azimuths, int threads) {
  const Geometry g = geometryOf(h, frame);
  DecalLayers out;
  out.res = res;
  out.occlusion.assign(static_cast<size_t>(res.x) * res.y, glm::vec4(0.0f));
  out.interior.assign(out.occlusion.size(), 0);
  if (!(g.coveredMax.x > g.coveredMin.x)) return out;  // nothing drawn: nothing occludes
  const double step = std::min(g.dx, g.dy);
  forEachRow(res.y, threads, [&](int ty) {
    std::vector<Interval> marched[kDecalLayers], floating[kDecalLayers];
    for (int tx = 0; tx < res.x; ++tx) {
      const double px = (tx + 0.5) / res.x * g.lengthU, py = (ty + 0.5) / res.y * g.lengthV;
      const size_t texel = static_cast<size_t>(ty) * res.x + tx;
      const Columns columns = columnsAt(h, res, tx, ty);
      const uint8_t interior = interiorBits(h, columns);
      out.interior[texel] = interior;
      double sum[4][kDecalLayers] = {};  // per column the centre lies in
      const double jitter = texelJitter(tx, ty);
      for (int a = 0; a < azimuths; ++a) {
        const double phi = 2.0 * std::numbers::pi * (a + jitter) / azimuths;
        const double cx = std::cos(phi), cy = std::sin(phi);
        // Where the line leaves the covered rectangle (slab test); nothing occludes beyond.
        double r0 = 0.0, r1 = std::numeric_limits<double>::infinity();
        const double o[2] = {px, py}, d[2] = {cx, cy};
        for (int c = 0; c < 2; ++c) {
          const double lo = c ? g.coveredMin.y : g.coveredMin.x,
                       hi = c ? g.coveredMax.y : g.coveredMax.x;
          if (std::abs(d[c]) < 1e-12) {
            if (o[c] < lo || o[c] > hi) r1 = -1.0;
            continue;
          }
          double a0 = (lo - o[c]) / d[c], a1 = (hi - o[c]) / d[c];
          if (a0 > a1) std::swap(a0, a1);
          r0 = std::max(r0, a0);
          r1 = std::min(r1, a1);
        }
        double grounded[kDecalLayers] = {0, 0, 0, 0};
        for (auto& f : marched) f.clear();
        for (long m = std::max(1L, static_cast<long>(std::ceil(r0 / step))); m * step <= r1; ++m) {
          const double r = m * step;
          const double qx = px + r * cx, qy = py + r * cy;
          const int ix = static_cast<int>(qx / g.dx), iy = static_cast<int>(qy / g.dy);
          if (ix < 0 || iy < 0 || ix >= h.res.x || iy >= h.res.y) continue;
          const size_t i = h.index(ix, iy);
          if (!h.covered[i]) continue;
          const double top = h.top[i] * g.height, bottom = h.bottom[i] * g.height;
          for (int k = 0; k < kDecalLayers; ++k) {
            const double z = kDecalLayerHeight[k] * g.height;
            if (top <= z) continue;
            if (bottom <= z)
              grounded[k] = std::max(grounded[k], (top - z) / r);
            else
              marched[k].push_back({(bottom - z) / r, (top - z) / r});
          }
        }
        for (int j = 0; j < columns.count; ++j) {
          // An overhang straight above the point covers the zenith.
          const size_t own = columns.index[j];
          for (int k = 0; k < kDecalLayers; ++k) {
            // One column (the usual case off the even multiples) may take the marched list.
            std::vector<Interval>& intervals =
                columns.count == 1 ? marched[k] : (floating[k] = marched[k]);
            if (h.covered[own] && h.bottom[own] > kDecalLayerHeight[k])
              intervals.push_back({(h.bottom[own] - kDecalLayerHeight[k]) * g.height / (0.5 * step),
                                   std::numeric_limits<double>::infinity()});
            sum[j][k] += azimuthOcclusion(grounded[k], intervals);
          }
        }
      }
      for (int k = 0; k < kDecalLayers; ++k) {
        // Interior where inside every column; otherwise the mean over the columns it is
        // outside of (an interior 1 here would bleed round the outline as the fill prevents).
        double mean = 0.0;
        int outside = 0;
        for (int j = 0; j < columns.count; ++j)
          if (!((interiorBits(h, columns.index[j]) >> k) & 1)) {
            mean += sum[j][k] / azimuths;
            ++outside;
          }
        out.occlusion[texel][k] = outside ? static_cast<float>(mean / outside) : 1.0f;
      }
    }
  });
  return out;
}

DecalLayers traceDecalRays(const TriangleMesh& world, const HeightField& h, const DecalFrame& frame,
                           glm::ivec2 res, int raysPerPoint, int threads) {
  const Geometry g = geometryOf(h, frame);
  const raytrace::RayScene rays(world);
  const glm::dvec3 T = frame.u / g.lengthU, V = frame.v / g.lengthV, N = frame.n / g.height;
  const int side = stratifiedSide(raysPerPoint);
  const double scale = std::max({g.lengthU, g.lengthV, g.height});
  DecalLayers out;
  out.res = res;
  out.occlusion.assign(static_cast<size_t>(res.x) * res.y, glm::vec4(0.0f));
  out.interior.assign(out.occlusion.size(), 0);
  forEachRow(res.y, threads, [&](int ty) {
    for (int tx = 0; tx < res.x; ++tx) {
      const double s = (tx + 0.5) / res.x, t = (ty + 0.5) / res.y;
      const size_t texel = static_cast<size_t>(ty) * res.x + tx;
      const Columns columns = columnsAt(h, res, tx, ty);
      const uint8_t interior = interiorBits(h, columns);
      out.interior[texel] = interior;
      const double jitter = texelJitter(tx, ty);
      for (int k = 0; k < kDecalLayers; ++k) {
        if ((interior >> k) & 1) {
          out.occlusion[texel][k] = 1.0f;
          continue;
        }
        // Lifted a hair off the plane so a ray does not start on the object's base face.
        const glm::dvec3 p =
            frame.origin + s * frame.u + t * frame.v + (kDecalLayerHeight[k] + 1e-5) * frame.n;
        int hits = 0;
        for (int i = 0; i < side; ++i)
          for (int j = 0; j < side; ++j) {
            const double u1 = (i + 0.5) / side, u2 = (j + jitter) / side;
            const double r = std::sqrt(u1), phi = 2.0 * std::numbers::pi * u2;
            const glm::dvec3 dir =
                r * std::cos(phi) * T + r * std::sin(phi) * V + std::sqrt(1.0 - u1) * N;
            if (rays.occluded(glm::vec3(p), glm::vec3(dir), static_cast<float>(1e-6 * scale),
                              std::numeric_limits<float>::infinity()))
              ++hits;
          }
        out.occlusion[texel][k] = static_cast<float>(static_cast<double>(hits) / (side * side));
      }
    }
  });
  return out;
}

}  // namespace aof::bake
