#include "bake_gl/raster_renderer.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <numeric>
#include <utility>
#include <vector>

#include <meshoptimizer.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <glm/gtc/type_ptr.hpp>

#include "bake_gl/coverage_program.h"
#include "bake_gl/cubemap.h"
#include "bake_gl/depth_range.h"
#include "bake_gl/face_clip.h"
#include "bake_gl/morton.h"
#include "bake_gl/winding.h"
#include "base/error.h"
#include "gl/objects.h"
#include "gl/program.h"

namespace aof::bake {
namespace {

constexpr int kSlots = 32;  // voxels per draw (the shader holds 64 eyes)
constexpr size_t kClusterTriangles = 64;
static_assert(3 * kClusterTriangles <= 256, "a corner names its cluster's vertex in a byte");

struct AtlasVertex {
  glm::vec4 clip;  // in its face's camera, before the tile's placement in the atlas
  int32_t code;    // slot * 6 + face
};

struct Cluster {
  uint32_t firstIndex, indexCount;
  uint32_t firstVertex, vertexCount;  // its distinct vertices, in Level::clusterVertices
  glm::dvec3 centre;                  // relative to the object's centre
  double radius;
  // Where every triangle is culled as a back face (Level::planes): a normal cone
  // (meshopt_computeClusterBounds), so that an eye behind all of them skips the cluster at
  // once; otherwise cutoff > 1, which never does.
  glm::vec3 coneApex{0.0f}, coneAxis{0.0f};
  float coneCutoff = 2.0f;
};

// One simplification level of the whole mesh, its triangles split by the grid cell that holds
// their centroid; within a cell, clusters for per-face culling.
struct Level {
  std::vector<uint32_t> indices;  // cell-major, cluster-ordered within a cell
  std::vector<uint16_t> spans;    // per triangle of `indices`: the cells it touches (packSpan)
  // Per triangle of `indices`: its plane (unit normal, offset less a margin) where it belongs
  // to a closed component of this level (closedComponentTriangles), else zero, which never
  // culls; empty when the level has no closed component or culling is off.
  std::vector<glm::vec4> planes;
  std::vector<Cluster> clusters;
  // Per cluster, its distinct vertices (at most 3 * kClusterTriangles) in order of first use;
  // per corner of `indices`, that vertex's place in its cluster's list.
  std::vector<uint32_t> clusterVertices;
  std::vector<uint8_t> corners;
  std::vector<uint32_t> cellFirstCluster;  // kCells + 1 offsets into `clusters`
  std::vector<Box> cellBounds;             // per cell: see buildLevels
  double absoluteError = 0.0;              // object units
};

constexpr int kGrid = 4;  // cells per axis for the choice of level
constexpr int kCells = kGrid * kGrid * kGrid;
static_assert(kGrid <= 4, "a span packs two cells' coordinates in 2 bits each");

// floor and ceil of a float well inside int's range: truncation, corrected by one where it
// went the wrong way.
int floorInRange(float x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<float>(i) ? 1 : 0);
}
int ceilInRange(float x) {
  const int i = static_cast<int>(x);
  return i + (x > static_cast<float>(i) ? 1 : 0);
}

uint16_t packSpan(const glm::ivec3& lo, const glm::ivec3& hi) {
  return static_cast<uint16_t>(lo.x | lo.y << 2 | lo.z << 4 | hi.x << 6 | hi.y << 8 | hi.z << 10);
}

// Triangles sorted along a Morton curve and cut into runs of 64: compact clusters whose
// bounding spheres make per-face culling cheap.
Level clusterise(const std::vector<glm::vec3>& positions, const std::vector<uint32_t>& indices,
                 double error, const Box& b, const std::vector<glm::vec4>& planes = {}) {
  Level level;
  level.absoluteError = error;
  const glm::dvec3 extent = glm::max(b.size(), glm::dvec3(1e-30));
  // A triangle belongs to every cell its bounds touch: where cells of different levels meet,
  // each level then covers its whole cell and the gap is no wider than the levels' error
  // (overlaps cost a few duplicates, never coverage).
  std::vector<std::pair<uint64_t, uint32_t>> keyed;
  std::vector<uint16_t> spanOf(indices.size() / 3);
  auto cellOf = [&](const glm::dvec3& p) {
    return glm::min(glm::ivec3(glm::clamp((p - b.min) / extent, 0.0, 1.0) * double(kGrid)),
                    glm::ivec3(kGrid - 1));
  };
  for (size_t t = 0; t < indices.size() / 3; ++t) {
    Box tb;
    for (int k = 0; k < 3; ++k) tb.extend(glm::dvec3(positions[indices[3 * t + k]]));
    const uint64_t morton = mortonCode((tb.center() - b.min) / extent);
    const glm::ivec3 lo = cellOf(tb.min), hi = cellOf(tb.max);
    spanOf[t] = packSpan(lo, hi);
    for (int z = lo.z; z <= hi.z; ++z)
      for (int y = lo.y; y <= hi.y; ++y)
        for (int x = lo.x; x <= hi.x; ++x)
          keyed.push_back({(static_cast<uint64_t>((z * kGrid + y) * kGrid + x) << 32) | morton,
                           static_cast<uint32_t>(t)});
  }
  const size_t triangles = keyed.size();
  std::stable_sort(keyed.begin(), keyed.end());
  for (const auto& [key, t] : keyed) {
    for (int k = 0; k < 3; ++k) level.indices.push_back(indices[3 * t + k]);
    level.spans.push_back(spanOf[t]);
    if (!planes.empty()) level.planes.push_back(planes[t]);
  }
  level.cellFirstCluster.assign(kCells + 1, 0);
  // Per vertex, its place in the cluster being built.
  constexpr uint32_t kNoLocal = ~0u;
  std::vector<uint32_t> localOf(positions.size(), kNoLocal);
  for (size_t first = 0; first < triangles;) {
    const uint64_t cell = keyed[first].first >> 32;
    size_t count = 1;
    while (count < kClusterTriangles && first + count < triangles &&
           (keyed[first + count].first >> 32) == cell)
      ++count;
    ++level.cellFirstCluster[cell + 1];
    Box cb;
    for (size_t k = first * 3; k < (first + count) * 3; ++k)
      cb.extend(glm::dvec3(positions[level.indices[k]]));
    Cluster c{static_cast<uint32_t>(first * 3),
              static_cast<uint32_t>(count * 3),
              static_cast<uint32_t>(level.clusterVertices.size()),
              0,
              cb.center(),
              0.0};
    for (size_t k = first * 3; k < (first + count) * 3; ++k) {
      uint32_t& local = localOf[level.indices[k]];
      if (local == kNoLocal) {
        local = static_cast<uint32_t>(level.clusterVertices.size()) - c.firstVertex;
        level.clusterVertices.push_back(level.indices[k]);
      }
      level.corners.push_back(static_cast<uint8_t>(local));
    }
    c.vertexCount = static_cast<uint32_t>(level.clusterVertices.size()) - c.firstVertex;
    for (uint32_t j = c.firstVertex; j < c.firstVertex + c.vertexCount; ++j)
      localOf[level.clusterVertices[j]] = kNoLocal;
    for (size_t k = first * 3; k < (first + count) * 3; ++k)
      c.radius =
          std::max(c.radius, glm::length(glm::dvec3(positions[level.indices[k]]) - c.centre));
    bool allCulled = !level.planes.empty();
    for (size_t t = first; t < first + count && allCulled; ++t)
      allCulled = level.planes[t] != glm::vec4(0.0f);
    if (allCulled) {
      const meshopt_Bounds bounds =
          meshopt_computeClusterBounds(&level.indices[first * 3], count * 3, &positions[0].x,
                                       positions.size(), sizeof(glm::vec3));
      // A margin against the cone's float rounding (the per-triangle test keeps its own).
      if (bounds.cone_cutoff < 0.99f) {
        c.coneApex = glm::make_vec3(bounds.cone_apex);
        c.coneAxis = glm::make_vec3(bounds.cone_axis);
        c.coneCutoff = bounds.cone_cutoff + 1e-3f;
      }
    }
    level.clusters.push_back(c);
    first += count;
  }
  for (int c = 1; c <= kCells; ++c) level.cellFirstCluster[c] += level.cellFirstCluster[c - 1];
  return level;
}

class RasterRenderer final : public ConeRenderer {
 public:
  RasterRenderer(gl::Context& ctx, const TriangleMesh& object, int cube, double lodErrorTexels,
                 RasterStats* stats, RasterCulling culling)
      : gl_(ctx.api()),
        n_(cube),
        lodErrorTexels_(lodErrorTexels),
        culling_(culling),
        stats_(stats),
        bounds_(object.bounds()) {
    origin_ = bounds_.center();
    localBounds_ = {bounds_.min - origin_, bounds_.max - origin_};
    // Welded on position alone: the simplifier would otherwise treat glTF's normal and UV
    // seams as borders it may not move.
    WeldedMesh welded = weldPositions(object, origin_);
    positions_ = std::move(welded.positions);
    vertexCount_ = static_cast<uint32_t>(positions_.size());
    lastGroup_.assign(vertexCount_, ~0u);
    localIndex_.resize(6 * size_t{vertexCount_});
    halfTile_ = 0.5f * static_cast<float>(n_);
    if (!matchesCubeFaces(kFaceAxes)) throw Error("raster bake: face axes differ from cubeFaces()");
    GLint subpixelBits = 0;
    gl_.GetIntegerv(GL_SUBPIXEL_BITS, &subpixelBits);
    sampleMargin_ = sampleMarginPixels(subpixelBits);
    buildLevels(welded.indices);
    outsideLevel_.assign(levels_.size(), int8_t{-1});

    program_ = buildCoverageProgram(ctx, "cube_atlas.vert");
    reduce_ = gl::buildProgram(ctx, {.compute = "cube_reduce.comp"});
    atlasW_ = 6 * n_;
    atlasH_ = kSlots * n_;
    if (atlasH_ > 16384) throw Error("raster bake: cubemap size too large for the atlas");

    vertexBuffer_ = gl::Buffer(gl_);
    CubemapTable table(n_);
    std::vector<glm::vec4> weighted(static_cast<size_t>(6) * n_ * n_);
    for (int f = 0; f < 6; ++f)
      for (int j = 0; j < n_; ++j)
        for (int i = 0; i < n_; ++i) {
          const double w = table.solidAngle(i, j);
          weighted[(static_cast<size_t>(f) * n_ + j) * n_ + i] =
              glm::vec4(glm::vec3(w * table.direction(f, i, j)), static_cast<float>(w));
        }
    weightBuffer_ = gl::Buffer(gl_);
    gl_.BindBuffer(GL_SHADER_STORAGE_BUFFER, weightBuffer_.id());
    gl_.BufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(weighted.size() * 16),
                   weighted.data(), GL_STATIC_DRAW);
    sumBuffer_ = gl::Buffer(gl_);
    gl_.BindBuffer(GL_SHADER_STORAGE_BUFFER, sumBuffer_.id());
    gl_.BufferData(GL_SHADER_STORAGE_BUFFER, kSlots * 2 * 16, nullptr, GL_DYNAMIC_READ);

    vao_ = gl::VertexArray(gl_);
    indexBuffer_ = gl::Buffer(gl_);
    gl_.BindVertexArray(vao_.id());
    gl_.BindBuffer(GL_ARRAY_BUFFER, vertexBuffer_.id());
    gl_.EnableVertexAttribArray(0);
    gl_.VertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, sizeof(AtlasVertex), nullptr);
    gl_.EnableVertexAttribArray(1);
    gl_.VertexAttribIPointer(1, 1, GL_INT, sizeof(AtlasVertex),
                             reinterpret_cast<void*>(offsetof(AtlasVertex, code)));
    gl_.BindVertexArray(0);
    atlas_ = gl::Texture(gl_);
    gl_.BindTexture(GL_TEXTURE_2D, atlas_.id());
    gl_.TexStorage2D(GL_TEXTURE_2D, 1, GL_R8, atlasW_, atlasH_);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    depth_ = gl::Renderbuffer(gl_);
    gl_.BindRenderbuffer(GL_RENDERBUFFER, depth_.id());
    gl_.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, atlasW_, atlasH_);
    fbo_ = gl::Framebuffer(gl_);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, atlas_.id(), 0);
    gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_.id());
    if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw Error("raster bake: the atlas framebuffer is incomplete");
    gl::checkError(gl_, "raster bake setup");
  }

  // Batch by batch, with the next batch culled on the CPU while GL (llvmpipe's rasteriser
  // threads, or a GPU) renders the one just submitted, before its reduction is read back.
  void render(std::span<const glm::dvec3> centres, std::span<ConeSums> out) override {
    auto count = [&](size_t first) { return std::min<size_t>(kSlots, centres.size() - first); };
    if (centres.empty()) return;
    cullBatch(centres.first(count(0)));
    drawBatch();
    for (size_t first = 0; first < centres.size(); first += kSlots) {
      const size_t next = first + kSlots;
      const bool more = next < centres.size();
      if (more) cullBatch(centres.subspan(next, count(next)));
      reduceBatch(out.subspan(first, count(first)));
      if (more) drawBatch();
    }
  }

 private:
  // The level's triangles with, when culling back faces, its closed components' planes and a
  // probe for the winding number of those components.
  void addLevel(const std::vector<uint32_t>& indices, double error) {
    std::vector<glm::vec4> planes;
    std::unique_ptr<WindingProbe> probe;
    if (culling_.backFaces) {
      const std::vector<uint8_t> closed = closedComponentTriangles(positions_, indices);
      probe = std::make_unique<WindingProbe>(positions_, indices, closed, localBounds_);
      if (probe->empty()) {
        probe.reset();
      } else {
        // A triangle is culled when the eye lies behind its plane by more than float noise.
        const double margin = 1e-6 * glm::length(localBounds_.size());
        planes.assign(closed.size(), glm::vec4(0.0f));
        for (size_t t = 0; t < closed.size(); ++t) {
          if (!closed[t]) continue;
          const glm::dvec3 a(positions_[indices[3 * t]]), b(positions_[indices[3 * t + 1]]),
              c(positions_[indices[3 * t + 2]]);
          const glm::dvec3 n = glm::cross(b - a, c - a);
          if (glm::length(n) == 0.0) continue;
          const glm::dvec3 unit = n / glm::length(n);
          planes[t] = glm::vec4(glm::vec3(unit), static_cast<float>(glm::dot(unit, a) - margin));
        }
      }
    }
    levels_.push_back(clusterise(positions_, indices, error, localBounds_, planes));
    probes_.push_back(std::move(probe));
  }

  void buildLevels(const std::vector<uint32_t>& indices) {
    addLevel(indices, 0.0);
    if (lodErrorTexels_ > 0.0 && indices.size() >= 3 * 512) addSimplifiedLevels(indices);
    // Per level and cell, where that level's error can be seen from: the cell's box of the
    // grid (where the surface it stands for lies) and the bounds of the level's triangles
    // listed in the cell (a coarse triangle reaches beyond its cell).
    const glm::dvec3 cellSize = localBounds_.size() / double(kGrid);
    for (Level& l : levels_) {
      l.cellBounds.assign(kCells, Box{});
      for (int z = 0; z < kGrid; ++z)
        for (int y = 0; y < kGrid; ++y)
          for (int x = 0; x < kGrid; ++x) {
            const int c = (z * kGrid + y) * kGrid + x;
            const glm::dvec3 lo = localBounds_.min + glm::dvec3(x, y, z) * cellSize;
            Box& b = l.cellBounds[c];
            b = Box{lo, lo + cellSize};
            for (uint32_t k = l.cellFirstCluster[c]; k < l.cellFirstCluster[c + 1]; ++k) {
              const Cluster& cl = l.clusters[k];
              b.extend(cl.centre - glm::dvec3(cl.radius));
              b.extend(cl.centre + glm::dvec3(cl.radius));
            }
          }
    }
  }

  void addSimplifiedLevels(const std::vector<uint32_t>& indices) {
    const float scale =
        meshopt_simplifyScale(&positions_[0].x, positions_.size(), sizeof(glm::vec3));
    for (float relative : {0.002f, 0.005f, 0.01f, 0.02f, 0.04f, 0.08f, 0.16f}) {
      std::vector<uint32_t> simplified(indices.size());
      float achieved = 0.0f;
      const size_t n =
          meshopt_simplify(simplified.data(), indices.data(), indices.size(), &positions_[0].x,
                           positions_.size(), sizeof(glm::vec3), 0, relative, 0, &achieved);
      simplified.resize(n);
      if (n == 0 || n > levels_.back().indices.size() * 7 / 10)
        continue;  // keep only real reductions
      addLevel(simplified, static_cast<double>(achieved) * scale);
    }
  }

  // The coarsest level whose error, seen from `eye` at the cell's nearest point, stays under
  // lodErrorTexels of the smallest texel (an N x N face's corner texel subtends about
  // (2 / N) / 3 rad).  Cells meet with gaps no wider than the coarser level's error.
  const Level& levelFor(const glm::dvec3& eye, int cell) const {
    const Level* best = &levels_[0];
    for (const Level& l : levels_) {
      const Box& b = l.cellBounds[cell];
      const double distance = glm::length(eye - glm::clamp(eye, b.min, b.max));
      if (l.absoluteError <= lodErrorTexels_ * (2.0 / n_) / 3.0 * distance) best = &l;
    }
    return *best;
  }

  bool outside(const Level& level, const glm::dvec3& eye) {
    const size_t l = static_cast<size_t>(&level - levels_.data());
    if (l == 0) return true;  // probed for the voxel
    if (outsideLevel_[l] < 0)
      outsideLevel_[l] = probes_[l]->side(eye) == WindingProbe::Side::Outside ? 1 : 0;
    return outsideLevel_[l] == 1;
  }

  // Whether a triangle's three projected corners may cover a sample of the tile, with a margin
  // for GL's own rounding and sub-pixel snapping (sampleMarginPixels), so that it never drops a
  // triangle GL would sample: false when their box holds no sample on one axis, or when it
  // holds a few and each lies clearly outside one of the triangle's edges.
  bool holdsSamples(const glm::vec2& pa, const glm::vec2& pb, const glm::vec2& pc) const {
    const float kMargin = sampleMargin_;
    const glm::vec2 lo = glm::min(glm::min(pa, pb), pc) - (0.5f + kMargin);
    const glm::vec2 hi = glm::max(glm::max(pa, pb), pc) - (0.5f - kMargin);
#if defined(__SSE2__)
    // The box test below without branches: an integer lies in [clamped lo, clamped hi] on an
    // axis exactly when floor(clamped hi) >= clamped lo.
    {
      const __m128 l = _mm_setr_ps(lo.x, lo.y, 0.0f, 0.0f),
                   h = _mm_setr_ps(hi.x, hi.y, -1.0f, -1.0f);
      const __m128 clampedLo = _mm_min_ps(_mm_max_ps(l, _mm_setzero_ps()), _mm_set1_ps(float(n_)));
      const __m128 clampedHi =
          _mm_min_ps(_mm_max_ps(h, _mm_set1_ps(-1.0f)), _mm_set1_ps(float(n_ - 1)));
      const __m128 truncated = _mm_cvtepi32_ps(_mm_cvttps_epi32(clampedHi));
      const __m128 floorHi =
          _mm_sub_ps(truncated, _mm_and_ps(_mm_cmpgt_ps(truncated, clampedHi), _mm_set1_ps(1.0f)));
      if ((_mm_movemask_ps(_mm_cmpge_ps(floorHi, clampedLo)) & 3) != 3) return false;
    }
#endif
    glm::ivec2 first, last;
    for (int axis = 0; axis < 2; ++axis) {
      // Clamped first, the same integers as max(0, ceil(lo)) and min(n - 1, floor(hi)), without
      // the library calls ceilf and floorf are on baseline x86-64.
      first[axis] = ceilInRange(std::clamp(lo[axis], 0.0f, static_cast<float>(n_)));
      last[axis] = floorInRange(std::clamp(hi[axis], -1.0f, static_cast<float>(n_ - 1)));
      if (first[axis] > last[axis]) return false;
    }
    if (!culling_.edges) return true;
    const glm::ivec2 count = last - first + 1;
    if (count.x * count.y > 4) return true;
    auto cross = [](const glm::vec2& u, const glm::vec2& v) { return u.x * v.y - u.y * v.x; };
    const float area = cross(pb - pa, pc - pa);
    if (std::abs(area) < 1e-6f) return true;  // nearly edge-on: left to GL
    const float side = area > 0.0f ? 1.0f : -1.0f;
    const std::array<glm::vec2, 3> from{pa, pb, pc}, edge{pb - pa, pc - pb, pa - pc};
    std::array<float, 3> slack;  // an edge's margin in its function's units
    for (int e = 0; e < 3; ++e) slack[e] = kMargin * glm::length(edge[e]);
    for (int y = first.y; y <= last.y; ++y)
      for (int x = first.x; x <= last.x; ++x) {
        const glm::vec2 sample(static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
        bool outside = false;
        for (int e = 0; e < 3 && !outside; ++e)
          outside = side * cross(edge[e], sample - from[e]) < -slack[e];
        if (!outside) return true;
      }
    return false;
  }

  // A triangle listed in several cells is drawn from the first of them that chose its level.
  bool drawnFrom(const Level& level, int cell, size_t triangle) const {
    const uint32_t span = level.spans[triangle];
    if ((span & 63u) == span >> 6) return true;  // one cell: its low corner is its high one
    const int lx = span & 3, ly = span >> 2 & 3, lz = span >> 4 & 3;
    const int hx = span >> 6 & 3, hy = span >> 8 & 3, hz = span >> 10 & 3;
    for (int z = lz; z <= hz; ++z)
      for (int y = ly; y <= hy; ++y)
        for (int x = lx; x <= hx; ++x) {
          const int other = (z * kGrid + y) * kGrid + x;
          if (chosen_[other] == &level) return other == cell;
        }
    return false;
  }

  // What a triangle's corners need to join a face's list for the current voxel.
  struct FaceDraw {
    size_t slot;
    glm::vec3 eye;
    float depthA, depthB;
    uint32_t group;  // the voxel's number for lastGroup_
  };

  // Appends a triangle (its cluster's vertices and the corners' places among them) to face f's
  // list, each vertex copied once per face and voxel.
  void emit(const FaceDraw& d, int f, const uint32_t* clusterVertex, const uint8_t* corner) {
    const int32_t code = static_cast<int32_t>(d.slot) * 6 + f;
    for (int j = 0; j < 3; ++j) {
      const uint32_t v = clusterVertex[corner[j]];
      if (lastGroup_[v] != d.group) {
        lastGroup_[v] = d.group;
        std::fill_n(&localIndex_[6 * v], 6, ~0u);
      }
      uint32_t& local = localIndex_[6 * v + f];
      if (local == ~0u) {
        local = static_cast<uint32_t>(faceVertices_[f].size());
        faceVertices_[f].push_back(
            {clipPosition(f, positions_[v] - d.eye, d.depthA, d.depthB), code});
      }
      faceIndices_[f].push_back(local);
    }
  }

  // The batch's triangles for every voxel's six faces, into indices_ and vertices_.
  void cullBatch(std::span<const glm::dvec3> centres) {
    const double kSqrt2 = std::sqrt(2.0);
    indices_.clear();
    vertices_.clear();
    batchFar_ = 0.0f;
    for (size_t s = 0; s < centres.size(); ++s) {
      const glm::dvec3 eye = centres[s] - origin_;
      const glm::vec3 eyeF(eye);
      // Back faces of closed components can never be the nearest surface for a voxel outside
      // all of them; inside one (where the interior test needs them) everything is drawn.  A
      // simplified level's back faces are culled where the voxel is outside the full mesh's
      // closed components and that level's.
      const WindingProbe::Side side =
          probes_[0] ? probes_[0]->side(eye) : WindingProbe::Side::Unknown;
      const bool cullBack = side == WindingProbe::Side::Outside;
      if (stats_ && cullBack) ++stats_->voxelsCullingBackFaces;
      std::fill(outsideLevel_.begin(), outsideLevel_.end(), int8_t{-1});
      // The perspective projection of a 90-degree face, near = 1e-5 far (depth_range.h).
      const float farPlane = static_cast<float>(depthRangeFor(localBounds_, eye).farPlane);
      batchFar_ = std::max(batchFar_, farPlane);
      const float nearPlane = farPlane * 1.0e-5f;
      const float depthA = (farPlane + nearPlane) / (nearPlane - farPlane);
      const float depthB = 2.0f * farPlane * nearPlane / (nearPlane - farPlane);
      for (int cell = 0; cell < kCells; ++cell) chosen_[cell] = &levelFor(eye, cell);
      // One pass over the clusters and triangles for all six faces; each face's triangles go
      // to their own list, in the order of cells, clusters and triangles, with a compact copy
      // of the vertices they use (llvmpipe shades index ranges, not just used indices), and
      // the lists follow one another face by face.
      for (int f = 0; f < 6; ++f) {
        faceVertices_[f].clear();
        faceIndices_[f].clear();
      }
      const FaceDraw draw{s, eyeF, depthA, depthB, groupCounter_++};
      for (int cell = 0; cell < kCells; ++cell) {
        const Level& level = *chosen_[cell];
        const bool cullHere = cullBack && !level.planes.empty() && outside(level, eye);
        for (uint32_t ci = level.cellFirstCluster[cell]; ci < level.cellFirstCluster[cell + 1];
             ++ci) {
          const Cluster& c = level.clusters[ci];
          if (cullHere && culling_.cones &&
              glm::dot(glm::normalize(c.coneApex - eyeF), c.coneAxis) >= c.coneCutoff) {
            if (stats_) stats_->clustersBackFacing += 6;
            continue;
          }
          // The faces whose frustum the cluster's sphere (widened by sqrt 2) may reach.
          const glm::dvec3 d = c.centre - eye;
          const double r = c.radius * kSqrt2;
          const bool containsEye = glm::dot(d, d) <= c.radius * c.radius;
          // Where the sphere lies inside one face's frustum by more than the float rounding
          // of its vertices seen from the eye, that face is the only one each of them is
          // inside, and in front of: the sole face, whose outcodes need not be formed.
          const double margin = 1e-5 * (glm::length(c.centre) + glm::length(eye) + c.radius);
          uint32_t faces = 0;
          int soleFace = -1;
          for (int f = 0; f < 6; ++f) {
            const FaceAxes& a = kFaceAxes[f];
            const double fw = a.forwardSign * d[a.forward], rw = a.rightSign * d[a.right],
                         uw = a.upSign * d[a.up];
            if (containsEye || !(fw - rw < -r || fw + rw < -r || fw - uw < -r || fw + uw < -r))
              faces |= 1u << f;
            const double inner = r + margin;
            if (!containsEye && fw - rw > inner && fw + rw > inner && fw - uw > inner &&
                fw + uw > inner)
              soleFace = f;
          }
          if (!faces) continue;
          const uint32_t* clusterVertex = &level.clusterVertices[c.firstVertex];
          const uint32_t firstTriangle = c.firstIndex / 3, triangleCount = c.indexCount / 3;
          auto backFacing = [&](uint32_t triangle) {
            const glm::vec4& plane = level.planes[triangle];
            return glm::dot(glm::vec3(plane), eyeF) < plane.w;
          };
          if (soleFace >= 0 && culling_.soleFace) {
            if (stats_) ++stats_->clustersInOneFace;
            const int f = soleFace;
            for (uint32_t j = 0; j < c.vertexCount; ++j)
              soleTile_[j] = tilePosition(f, positions_[clusterVertex[j]] - eyeF, halfTile_);
            for (uint32_t triangle = firstTriangle; triangle < firstTriangle + triangleCount;
                 ++triangle) {
              if (cullHere && backFacing(triangle)) continue;
              if (!drawnFrom(level, cell, triangle)) continue;
              const uint8_t* corner = &level.corners[3 * triangle];
              if (culling_.sampleless &&
                  !holdsSamples(soleTile_[corner[0]], soleTile_[corner[1]], soleTile_[corner[2]])) {
                if (stats_) ++stats_->trianglesWithoutSamples;
                continue;
              }
              emit(draw, f, clusterVertex, corner);
            }
            continue;
          }
          // Otherwise the cluster's vertices' outcodes, each vertex once, and without
          // branches, per triangle the faces it may be drawn on, each face's bit where its
          // outcode starts: not a back face, and not wholly outside one side of that face's
          // frustum or behind its eye (cheaper here than in GL's front end). Bit
          // kOutcodeBits * f of `outside` ORs face f's outcode bits.
          for (uint32_t j = 0; j < c.vertexCount; ++j)
            clusterOutcode_[j] = clipOutcodesFast(positions_[clusterVertex[j]] - eyeF, halfTile_,
                                                  &clusterTile_[6 * j]);
          uint32_t facesAt = 0;
          for (int f = 0; f < 6; ++f) facesAt |= (faces >> f & 1u) << (kOutcodeBits * f);
          uint32_t candidates = 0;
          for (uint32_t t = 0; t < triangleCount; ++t) {
            const uint8_t* corner = &level.corners[3 * (firstTriangle + t)];
            const uint32_t allOutside = clusterOutcode_[corner[0]] & clusterOutcode_[corner[1]] &
                                        clusterOutcode_[corner[2]];
            const uint32_t outside =
                allOutside | allOutside >> 1 | allOutside >> 2 | allOutside >> 3 | allOutside >> 4;
            uint32_t drawn = facesAt & ~outside;
            if (cullHere) drawn = backFacing(firstTriangle + t) ? 0u : drawn;
            candidate_[candidates] = {t, drawn};
            candidates += drawn != 0u ? 1u : 0u;
          }
          for (uint32_t n = 0; n < candidates; ++n) {
            const uint32_t triangle = firstTriangle + candidate_[n].triangle;
            if (!drawnFrom(level, cell, triangle)) continue;
            const uint8_t* corner = &level.corners[3 * triangle];
            const uint32_t anyBehind = clusterOutcode_[corner[0]] | clusterOutcode_[corner[1]] |
                                       clusterOutcode_[corner[2]];
            for (uint32_t bits = candidate_[n].faces; bits != 0u; bits &= bits - 1u) {
              const int f = std::countr_zero(bits) / kOutcodeBits;
              // A triangle in front of the eye lies within its corners' projection; when that
              // box holds no sample of the tile, the triangle covers none and changes nothing.
              const bool inFront = !(anyBehind >> (kOutcodeBits * f) & kBehind);
              if (culling_.sampleless && inFront &&
                  !holdsSamples(clusterTile_[6 * corner[0] + f], clusterTile_[6 * corner[1] + f],
                                clusterTile_[6 * corner[2] + f])) {
                if (stats_) ++stats_->trianglesWithoutSamples;
                continue;
              }
              emit(draw, f, clusterVertex, corner);
            }
          }
        }
      }
      for (int f = 0; f < 6; ++f) {
        const uint32_t base = static_cast<uint32_t>(vertices_.size());
        vertices_.insert(vertices_.end(), faceVertices_[f].begin(), faceVertices_[f].end());
        for (uint32_t i : faceIndices_[f]) indices_.push_back(base + i);
      }
      if (stats_) stats_->trianglesNaive += 6 * levels_[0].indices.size() / 3;
    }
    if (stats_) stats_->trianglesSubmitted += indices_.size() / 3;
  }

  // Clears the atlas and draws the culled batch into it; the flush starts GL on it.
  void drawBatch() {
    gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    gl_.Viewport(0, 0, atlasW_, atlasH_);
    gl_.ClearColor(0, 0, 0, 0);
    gl_.ClearDepthf(1.0f);
    gl_.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (!indices_.empty()) {
      gl_.UseProgram(program_.id());
      gl_.Uniform1i(gl_.GetUniformLocation(program_.id(), "tileSize"), n_);
      gl_.Uniform2f(gl_.GetUniformLocation(program_.id(), "atlasSize"), static_cast<float>(atlasW_),
                    static_cast<float>(atlasH_));
      gl_.Uniform1f(gl_.GetUniformLocation(program_.id(), "inverseFar"), 1.0f / batchFar_);
      gl_.BindVertexArray(vao_.id());
      gl_.BindBuffer(GL_ARRAY_BUFFER, vertexBuffer_.id());
      gl_.BufferData(GL_ARRAY_BUFFER,
                     static_cast<GLsizeiptr>(vertices_.size() * sizeof(AtlasVertex)),
                     vertices_.data(), GL_STREAM_DRAW);
      gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, indexBuffer_.id());
      gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices_.size() * 4),
                     indices_.data(), GL_STREAM_DRAW);
      gl_.Enable(GL_DEPTH_TEST);
      gl_.DepthFunc(GL_LESS);
      gl_.Disable(GL_CULL_FACE);
      gl_.FrontFace(GL_CCW);
      for (int k = 0; k < 4; ++k) gl_.Enable(GL_CLIP_DISTANCE0_EXT + k);
      gl_.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(indices_.size()), GL_UNSIGNED_INT,
                       nullptr);
      for (int k = 0; k < 4; ++k) gl_.Disable(GL_CLIP_DISTANCE0_EXT + k);
    }
    gl_.Flush();
  }

  // The drawn batch's cone sums: reduced in the atlas, five numbers per voxel read back.
  void reduceBatch(std::span<ConeSums> out) {
    gl_.UseProgram(reduce_.id());
    gl_.ActiveTexture(GL_TEXTURE0);
    gl_.BindTexture(GL_TEXTURE_2D, atlas_.id());
    gl_.Uniform1i(gl_.GetUniformLocation(reduce_.id(), "atlas"), 0);
    gl_.Uniform1i(gl_.GetUniformLocation(reduce_.id(), "tileSize"), n_);
    gl_.BindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, weightBuffer_.id());
    gl_.BindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, sumBuffer_.id());
    gl_.DispatchCompute(static_cast<GLuint>(out.size()), 1, 1);
    gl_.MemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT | GL_SHADER_STORAGE_BARRIER_BIT);
    gl_.BindBuffer(GL_SHADER_STORAGE_BUFFER, sumBuffer_.id());
    const auto* sums = static_cast<const float*>(gl_.MapBufferRange(
        GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLsizeiptr>(out.size() * 32), GL_MAP_READ_BIT));
    if (!sums) throw Error("raster bake: cannot map the reduction buffer");
    for (size_t s = 0; s < out.size(); ++s) {
      const float* v = sums + 8 * s;
      out[s].weightedDirection = glm::dvec3(v[0], v[1], v[2]);
      out[s].covered = v[3];
      out[s].backFacing = v[4];
    }
    gl_.UnmapBuffer(GL_SHADER_STORAGE_BUFFER);
    gl::checkError(gl_, "raster bake");
  }

  const gl::Api& gl_;
  int n_;
  double lodErrorTexels_;
  RasterCulling culling_;
  RasterStats* stats_;
  std::vector<std::unique_ptr<WindingProbe>> probes_;  // per level, null without closed parts
  std::vector<int8_t> outsideLevel_;  // per level, for the current voxel: -1 not yet probed
  Box bounds_, localBounds_;
  glm::dvec3 origin_;
  std::vector<glm::vec3> positions_;
  uint32_t vertexCount_ = 0;
  std::vector<Level> levels_;
  std::array<const Level*, kCells> chosen_{};
  std::vector<uint32_t> indices_;
  std::vector<AtlasVertex> vertices_;
  // Per vertex and face, its place in the face's vertex list for the voxel numbered
  // lastGroup_[vertex], or ~0u.
  std::vector<uint32_t> lastGroup_, localIndex_;
  // The current cluster's vertices' outcodes and tile positions (clipOutcodes), and its
  // triangles that pass the branch-free tests with their faces.
  std::array<uint32_t, 3 * kClusterTriangles> clusterOutcode_{};
  std::array<glm::vec2, 6 * 3 * kClusterTriangles> clusterTile_{};
  std::array<glm::vec2, 3 * kClusterTriangles> soleTile_{};  // in the sole face's tile
  struct Candidate {
    uint32_t triangle, faces;  // within the cluster; face f at bit kOutcodeBits * f
  };
  std::array<Candidate, kClusterTriangles> candidate_{};
  std::array<std::vector<AtlasVertex>, 6> faceVertices_;
  std::array<std::vector<uint32_t>, 6> faceIndices_;
  float halfTile_ = 0.0f;
  float sampleMargin_ = 1.0f / 64.0f;  // sampleMarginPixels for this GL
  uint32_t groupCounter_ = 0;
  float batchFar_ = 0.0f;  // the culled batch's largest far plane, for its draw
  int atlasW_ = 0, atlasH_ = 0;
  gl::Program program_, reduce_;
  gl::Buffer vertexBuffer_, weightBuffer_, sumBuffer_, indexBuffer_;
  gl::VertexArray vao_;
  gl::Texture atlas_;
  gl::Renderbuffer depth_;
  gl::Framebuffer fbo_;
};

}  // namespace

float sampleMarginPixels(int subpixelBits) {
  // GL snaps window positions to 2^-bits px (GL ES requires at least 4 bits): each
  // corner moves by up to half of that, and the tile positions differ from GL's by float
  // rounding; four times a corner's largest move, and never under 1/64 px.
  const int bits = std::clamp(subpixelBits, 4, 16);
  return std::max(1.0f / 64.0f, 4.0f * std::ldexp(1.0f, -(bits + 1)));
}

std::unique_ptr<ConeRenderer> makeRasterRenderer(gl::Context& ctx, const TriangleMesh& object,
                                                 int cube, double lodErrorTexels,
                                                 RasterStats* stats, RasterCulling culling) {
  return std::make_unique<RasterRenderer>(ctx, object, cube, lodErrorTexels, stats, culling);
}

}  // namespace aof::bake
