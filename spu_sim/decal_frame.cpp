#include "spu_sim/decal_frame.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "base/decal.h"
#include "base/error.h"
#include "spu_sim/decal_table.h"
#include "spu_sim/frame_memory.h"

namespace aof::spu {
namespace {

// The corners of the decal's region, s and t in [0, 1], w in [-kDecalBelow, 1], in camera space.
std::array<glm::dvec3, 8> regionCorners(const apply::DecalInstance& d, const Camera& camera) {
  const glm::dmat4 cameraFromDecal = camera.worldToCamera() * d.worldFromDecal;
  std::array<glm::dvec3, 8> out;
  for (int i = 0; i < 8; ++i) {
    const glm::dvec4 c{(i & 1) ? 1.0 : 0.0, (i & 2) ? 1.0 : 0.0, (i & 4) ? 1.0 : -kDecalBelow, 1.0};
    out[i] = glm::dvec3(cameraFromDecal * c);
  }
  return out;
}

}  // namespace

std::vector<int> decalsInView(const apply::FieldSet& fields, const Camera& camera) {
  const double t = std::tan(0.5 * camera.yfov), ta = t * camera.aspect(), m = 1e-6;
  std::vector<int> out;
  for (std::size_t i = 0; i < fields.decals.size(); ++i) {
    const std::array<glm::dvec3, 8> c = regionCorners(fields.decals[i], camera);
    // As fieldCanTouchView: outside when every corner is beyond one plane of the view wedge.
    auto allOutside = [&](auto distance) {
      return std::all_of(c.begin(), c.end(),
                         [&](const glm::dvec3& p) { return distance(p) < -1e-9; });
    };
    if (allOutside([&](const glm::dvec3& p) { return -p.z; }) ||
        allOutside([&](const glm::dvec3& p) { return p.x - (ta + m) * p.z; }) ||
        allOutside([&](const glm::dvec3& p) { return -p.x - (ta + m) * p.z; }) ||
        allOutside([&](const glm::dvec3& p) { return p.y - (t + m) * p.z; }) ||
        allOutside([&](const glm::dvec3& p) { return -p.y - (t + m) * p.z; }))
      continue;
    out.push_back(static_cast<int>(i));
  }
  return out;
}

void layOutDecals(FrameMemory& frame, const apply::FieldSet& fields,
                  const std::vector<int>& decalOfEntry, std::size_t firstRange,
                  const Camera& camera, const apply::ApplySettings& settings) {
  for (const apply::DecalInstance& d : fields.decals)
    if (d.format != apply::FieldFormat::Rgba8)
      throw Error(
          "--engine spu applies only DXT5 decals (the runtime .aodecal blocks the SPU jobs DMA); "
          "decal '" +
          d.node + "' was loaded with --field-format float");
  MainMemory& mm = frame.memory;
  FrameLayout& L = frame.layout;
  DecalLayout& D = L.decals;
  D = DecalLayout{};
  D.onSelf = settings.decalOnSelf;
  D.count = static_cast<std::uint32_t>(decalOfEntry.size());
  D.tileHasDecal.assign(L.tileCount(), 0);
  if (D.count == 0) return;
  D.cullTableEa = mm.allocate("decal cull table", D.count * sizeof(FieldCullRecord));
  D.evalTableEa = mm.allocate("decal records", D.count * sizeof(DecalEvalRecord));
  const std::span<FieldCullRecord> cull = mm.hostSpan<FieldCullRecord>(D.cullTableEa);
  const std::span<DecalEvalRecord> eval = mm.hostSpan<DecalEvalRecord>(D.evalTableEa);
  for (std::uint32_t e = 0; e < D.count; ++e) {
    const apply::DecalInstance& d = fields.decals[decalOfEntry[e]];
    const std::vector<std::uint8_t>& blocks = d.dxt5.blocks;
    const Ea blocksEa =
        mm.allocate(d.node + " decal blocks", std::max<std::size_t>(blocks.size(), 16), 128);
    std::memcpy(mm.hostBytes(blocksEa).data(), blocks.data(), blocks.size());

    FieldCullRecord& c = cull[e];
    c = screenCullRecord(regionCorners(d, camera), L);
    c.textureEa = blocksEa;
    c.textureBytes = static_cast<std::uint32_t>(blocks.size());
    c.field = static_cast<std::uint32_t>(decalOfEntry[e]);

    DecalEvalRecord& r = eval[e];
    r = DecalEvalRecord{};
    const glm::dmat4 decalFromCamera = d.decalFromWorld * camera.cameraToWorld;
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 4; ++col)
        r.decalFromCamera[row][col] = static_cast<float>(decalFromCamera[col][row]);
    for (int a = 0; a < 3; ++a) r.planeNormal[a] = static_cast<float>(d.planeNormal[a]);
    for (int a = 0; a < 2; ++a) {
      r.texelScale[a] = static_cast<float>(d.res[a]);
      r.texelMax[a] = static_cast<float>(d.res[a] - 1);
      r.res[a] = static_cast<std::uint32_t>(d.res[a]);
    }
    r.blocksX = static_cast<std::uint32_t>(d.dxt5.header.blocks.x);
    r.blocksY = static_cast<std::uint32_t>(d.dxt5.header.blocks.y);
    r.blockPitch = r.blocksX * RuntimeDecalHeader::kBlockBytes;
    r.selfFirst = frame.classes.ownRange[firstRange + e].first;
    r.selfLast = frame.classes.ownRange[firstRange + e].last;
    r.blockBytes = c.textureBytes;
    r.blocksEa = blocksEa;
    r.decal = c.field;

    for (std::uint32_t j = 0; j < L.tileCount(); ++j) {
      const std::int64_t x0 = std::int64_t{j % L.tilesX()} * L.tile,
                         y0 = std::int64_t{j / L.tilesX()} * L.tile;
      if (c.screenX0 < x0 + L.tile && c.screenX1 > x0 && c.screenY0 < y0 + L.tile &&
          c.screenY1 > y0)
        D.tileHasDecal[j] = 1;
    }
  }
}

}  // namespace aof::spu
