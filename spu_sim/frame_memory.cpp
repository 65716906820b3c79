#include "spu_sim/frame_memory.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "apply/engine.h"
#include "base/error.h"
#include "spu_sim/decal_frame.h"
#include "spu_sim/normal_packing.h"

namespace aof::spu {
namespace {

std::uint32_t roundUp(std::uint64_t v, std::uint64_t a) {
  return static_cast<std::uint32_t>((v + a - 1) / a * a);
}

// Spare pixels at the end of every row: a tile job fetches whole 16-pixel iterations (and
// one more quadword of classes), which may run past the image's last column.
constexpr std::uint32_t kRowSparePixels = 2 * kIterationPixels;

std::array<glm::dvec3, 8> cameraCorners(const apply::FieldInstance& f, const Camera& camera) {
  const glm::dmat4 cameraFromObject = camera.worldToCamera() * f.worldFromObject;
  std::array<glm::dvec3, 8> out;
  for (int i = 0; i < 8; ++i) {
    const glm::dvec3 c{(i & 1) ? f.box.max.x : f.box.min.x, (i & 2) ? f.box.max.y : f.box.min.y,
                       (i & 4) ? f.box.max.z : f.box.min.z};
    out[i] = glm::dvec3(cameraFromObject * glm::dvec4(c, 1.0));
  }
  return out;
}

}  // namespace

bool fieldCanTouchView(const apply::FieldInstance& field, const Camera& camera) {
  const double t = std::tan(0.5 * camera.yfov), ta = t * camera.aspect();
  const std::array<glm::dvec3, 8> c = cameraCorners(field, camera);
  // Outside when every corner is beyond one plane of the view wedge (rays |x| <= ta d,
  // |y| <= t d at depth d = -z > 0), with a margin for rounding.
  auto allOutside = [&](auto distance) {
    return std::all_of(c.begin(), c.end(),
                       [&](const glm::dvec3& p) { return distance(p) < -1e-9; });
  };
  const double m = 1e-6;
  if (allOutside([&](const glm::dvec3& p) { return -p.z; })) return false;
  if (allOutside([&](const glm::dvec3& p) { return p.x - (ta + m) * p.z; }))
    return false;  // x >= -ta d
  if (allOutside([&](const glm::dvec3& p) { return -p.x - (ta + m) * p.z; }))
    return false;  // x <= ta d
  if (allOutside([&](const glm::dvec3& p) { return p.y - (t + m) * p.z; })) return false;
  if (allOutside([&](const glm::dvec3& p) { return -p.y - (t + m) * p.z; })) return false;
  return true;
}

FieldCullRecord screenCullRecord(const std::array<glm::dvec3, 8>& corners, const FrameLayout& L) {
  FieldCullRecord c{};
  bool behind = false;
  double px0 = 1e300, px1 = -1e300, py0 = 1e300, py1 = -1e300;
  for (int i = 0; i < 8; ++i) {
    c.cornerX[i] = static_cast<float>(corners[i].x);
    c.cornerY[i] = static_cast<float>(corners[i].y);
    c.cornerZ[i] = static_cast<float>(corners[i].z);
    const double d = -corners[i].z;
    if (d <= 1e-6) {
      behind = true;
      continue;
    }
    // Pixel coordinates whose centre ray passes through the corner.
    const double px = (corners[i].x / d - L.rayBiasX) / L.rayScaleX;
    const double py = (corners[i].y / d - L.rayBiasY) / L.rayScaleY;
    px0 = std::min(px0, px), px1 = std::max(px1, px);
    py0 = std::min(py0, py), py1 = std::max(py1, py);
  }
  auto clampPixel = [](double v, std::uint32_t size) {
    return static_cast<std::int32_t>(std::clamp(v, 0.0, static_cast<double>(size)));
  };
  const std::uint32_t w = L.width, h = L.height;
  c.screenX0 = behind ? 0 : clampPixel(std::floor(px0) - 1, w);
  c.screenX1 = behind ? static_cast<std::int32_t>(w) : clampPixel(std::ceil(px1) + 2, w);
  c.screenY0 = behind ? 0 : clampPixel(std::floor(py0) - 1, h);
  c.screenY1 = behind ? static_cast<std::int32_t>(h) : clampPixel(std::ceil(py1) + 2, h);
  return c;
}

std::unique_ptr<FrameMemory> layOutFrame(const GBuffer& g, const apply::FieldSet& fields,
                                         const apply::ApplySettings& settings, std::uint32_t tile) {
  if (tile < 8 || tile > 256 || tile % 4 != 0)
    throw std::invalid_argument("spu engine: tile must be a multiple of 4 in 8..256, got " +
                                std::to_string(tile));
  for (const apply::FieldInstance& f : fields.fields)
    if (f.format != apply::FieldFormat::Rgba8)
      throw Error(
          "--engine spu applies only RGBA8 fields (the runtime .aofield textures the SPU jobs "
          "DMA); "
          "field '" +
          f.node + "' was loaded with --field-format float");
  auto frame = std::make_unique<FrameMemory>();
  MainMemory& mm = frame->memory;
  FrameLayout& L = frame->layout;
  const Camera& camera = g.camera;
  const std::uint32_t w = static_cast<std::uint32_t>(g.width()),
                      h = static_cast<std::uint32_t>(g.height());
  L.width = w;
  L.height = h;
  L.tile = tile;
  L.settings.normalOffset = static_cast<float>(settings.normalOffset);
  L.settings.offsetAll = settings.offsetScope == apply::OffsetScope::All;
  L.settings.model = settings.model == OcclusionModel::Cone ? Occlusion::Cone : Occlusion::Cap;
  const double t = std::tan(0.5 * camera.yfov), ta = t * camera.aspect();
  L.rayScaleX = static_cast<float>(2.0 * ta / w);
  L.rayBiasX = static_cast<float>((1.0 / w - 1.0) * ta);
  L.rayScaleY = static_cast<float>(-2.0 * t / h);
  L.rayBiasY = static_cast<float>((1.0 - 1.0 / h) * t);

  // ---- the field table: the fields that can touch the view --------------------------------
  frame->tableEntryOf.assign(fields.fields.size(), -1);
  for (std::size_t i = 0; i < fields.fields.size(); ++i)
    if (fieldCanTouchView(fields.fields[i], camera)) {
      frame->tableEntryOf[i] = static_cast<int>(frame->fieldOfEntry.size());
      frame->fieldOfEntry.push_back(static_cast<int>(i));
      frame->entryNames.push_back(fields.fields[i].node);
    }
  std::vector<std::vector<std::uint8_t>> selfSets;
  std::size_t nodes = 0;
  for (int i : frame->fieldOfEntry) {
    selfSets.push_back(fields.fields[i].isSelf);
    nodes = std::max(nodes, fields.fields[i].isSelf.size());
  }
  // The decals' own objects are classes too, after the fields' (decal_frame.h).
  const std::vector<int> decalOfEntry = decalsInView(fields, camera);
  for (int i : decalOfEntry) {
    selfSets.push_back(fields.decals[i].isSelf);
    nodes = std::max(nodes, fields.decals[i].isSelf.size());
  }
  frame->classes = receiverClasses(selfSets, nodes);

  // ---- G-buffer planes: depth (+inf where no receiver), normal, class; AO out ----------------
  L.depthPitch = roundUp(4ull * (w + kRowSparePixels), 128);
  L.normalPitch = L.depthPitch;
  L.classPitch = roundUp(2ull * (w + kRowSparePixels), 128);
  L.aoPitch = roundUp(w, 128);
  L.depthEa = mm.allocate("depth", std::size_t{L.depthPitch} * h);
  L.normalEa = mm.allocate("normals", std::size_t{L.normalPitch} * h);
  L.classEa = mm.allocate("receiver classes", std::size_t{L.classPitch} * h);
  L.aoEa = mm.allocate("AO bytes", std::size_t{L.aoPitch} * h);
  const std::span<std::byte> depthBytes = mm.hostBytes(L.depthEa);
  const std::span<std::byte> normalBytes = mm.hostBytes(L.normalEa);
  const std::span<std::byte> classBytes = mm.hostBytes(L.classEa);
  const float notReceiver = std::numeric_limits<float>::infinity();
  for (std::uint32_t y = 0; y < h; ++y) {
    for (std::uint32_t x = 0; x < L.depthPitch / 4; ++x)
      std::memcpy(depthBytes.data() + std::size_t{y} * L.depthPitch + 4 * x, &notReceiver, 4);
    for (std::uint32_t x = 0; x < w; ++x) {
      const std::size_t i = g.index(static_cast<int>(x), static_cast<int>(y));
      glm::dvec3 n;
      if (!apply::receiverAt(g, i, &n)) continue;
      const std::uint32_t packed = encodeOctahedral(n.x, n.y, n.z);
      const std::uint16_t cls = frame->classes.classOf(g.objectId[i]);
      std::memcpy(depthBytes.data() + std::size_t{y} * L.depthPitch + 4 * x, &g.depth[i], 4);
      std::memcpy(normalBytes.data() + std::size_t{y} * L.normalPitch + 4 * x, &packed, 4);
      std::memcpy(classBytes.data() + std::size_t{y} * L.classPitch + 2 * x, &cls, 2);
    }
  }

  // ---- every field's texture: the .aofield payload (rows padded to 16 bytes) -----------------
  for (const apply::FieldInstance& f : fields.fields) {
    const std::vector<std::uint8_t>& texels = f.rgba8.texels;
    const Ea ea = mm.allocate(f.node + " texture", std::max<std::size_t>(texels.size(), 16));
    std::memcpy(mm.hostBytes(ea).data(), texels.data(), texels.size());
    frame->textureEa.push_back(ea);
  }

  L.fieldCount = static_cast<std::uint32_t>(frame->fieldOfEntry.size());
  layOutDecals(*frame, fields, decalOfEntry, frame->fieldOfEntry.size(), camera, settings);
  if (L.fieldCount == 0) return frame;
  L.cullTableEa = mm.allocate("field cull table", L.fieldCount * sizeof(FieldCullRecord));
  L.evalTableEa = mm.allocate("field records", L.fieldCount * sizeof(FieldEvalRecord));
  const std::span<FieldCullRecord> cull = mm.hostSpan<FieldCullRecord>(L.cullTableEa);
  const std::span<FieldEvalRecord> eval = mm.hostSpan<FieldEvalRecord>(L.evalTableEa);
  for (std::uint32_t e = 0; e < L.fieldCount; ++e) {
    const apply::FieldInstance& f = fields.fields[frame->fieldOfEntry[e]];
    FieldCullRecord& c = cull[e];
    c = screenCullRecord(cameraCorners(f, camera), L);
    c.textureEa = frame->textureEa[frame->fieldOfEntry[e]];
    c.textureBytes = static_cast<std::uint32_t>(f.rgba8.texels.size());
    c.field = static_cast<std::uint32_t>(frame->fieldOfEntry[e]);

    FieldEvalRecord& r = eval[e];
    r = FieldEvalRecord{};
    const glm::dmat4 objectFromCamera =
        f.objectFromWorld * camera.cameraToWorld;  // in double, then rounded
    const glm::dvec3 voxel = f.voxelSize();
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 4; ++col)
        r.objectFromCamera[row][col] = static_cast<float>(objectFromCamera[col][row]);
      r.boxMin[row] = static_cast<float>(f.box.min[row]);
      r.boxMax[row] = static_cast<float>(f.box.max[row]);
      r.gridScale[row] = static_cast<float>(1.0 / voxel[row]);
      r.gridBias[row] = static_cast<float>(-f.box.min[row] / voxel[row] - 0.5);
      r.gridMax[row] = static_cast<float>(f.res[row] - 1);
      for (int col = 0; col < 3; ++col) {
        r.normalToVoxel[row][col] = static_cast<float>(f.objectFromWorld[col][row] / voxel[row]);
        r.axisToWorld[row][col] = static_cast<float>(f.worldFromObject[col][row]);
      }
      r.res[row] = static_cast<std::uint32_t>(f.res[row]);
    }
    r.rowPitch = f.rgba8.header.rowPitch;
    r.slicePitch = f.rgba8.header.slicePitch;
    r.selfFirst = frame->classes.ownRange[e].first;
    r.selfLast = frame->classes.ownRange[e].last;
    r.textureBytes = c.textureBytes;
  }
  return frame;
}

}  // namespace aof::spu
