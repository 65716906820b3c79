// The lossless float form of a field: an OpenEXR image of Z slices stacked vertically.
#include <ImfChannelList.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>

#include <cmath>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/exr_slice.h"
#include "base/field.h"
#include "base/gbuffer.h"

namespace aof {

void writeFieldExr(const FieldVolume& f, const std::filesystem::path& path) {
  const int width = f.res.x, height = f.res.y * f.res.z;
  Imf::Header header(width, height);
  header.compression() = Imf::ZIP_COMPRESSION;
  for (const char* c : {"R", "G", "B", "A"}) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
  header.insert("aofield.version", Imf::IntAttribute(kFieldFormatVersion));
  header.insert("aofield.res", Imf::V3iAttribute(Imath::V3i(f.res.x, f.res.y, f.res.z)));
  header.insert("aofield.boxMin",
                Imf::V3dAttribute(Imath::V3d(f.box.min.x, f.box.min.y, f.box.min.z)));
  header.insert("aofield.boxMax",
                Imf::V3dAttribute(Imath::V3d(f.box.max.x, f.box.max.y, f.box.max.z)));
  header.insert("aofield.cube", Imf::IntAttribute(f.cube));
  header.insert("aofield.boundary", Imf::StringAttribute(std::string(toString(f.boundary))));
  header.insert("aofield.shellMaxA", Imf::FloatAttribute(f.shellMaxA));
  header.insert("aofield.method", Imf::StringAttribute(f.method));
  header.insert("aofield.layout",
                Imf::StringAttribute("z-slices stacked: row = z * res.y + y, column = x"));

  std::vector<float> planes[4];
  for (auto& p : planes) p.resize(f.voxelCount());
  for (size_t i = 0; i < f.voxelCount(); ++i)
    for (int c = 0; c < 4; ++c) planes[c][i] = f.voxels[i][c];
  Imf::FrameBuffer fb;
  const char* names[4] = {"R", "G", "B", "A"};
  for (int c = 0; c < 4; ++c)
    fb.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[c].data()),
                                   sizeof(float), sizeof(float) * width));
  AtomicFile out(path);
  try {
    Imf::OutputFile file(out.temporaryPath().c_str(), header, 1);
    file.setFrameBuffer(fb);
    file.writePixels(height);
  } catch (const std::exception& e) {
    throw Error(path.string() + ": cannot write EXR: " + e.what());
  }
  out.commit();
}

FieldVolume readFieldExr(const std::filesystem::path& path) {
  checkExrHeader(path);
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& h = file.header();
    auto need = [&](const char* name) {
      if (h.find(name) == h.end())
        throw Error(path.string() + ": not an aofield EXR (no " + std::string(name) + ")");
    };
    for (const char* a : {"aofield.version", "aofield.res", "aofield.boxMin", "aofield.boxMax",
                          "aofield.cube", "aofield.boundary"})
      need(a);
    FieldVolume f;
    const int version = h.typedAttribute<Imf::IntAttribute>("aofield.version").value();
    if (version != kFieldFormatVersion)
      throw Error(path.string() + ": aofield EXR version " + std::to_string(version) +
                  " is not supported");
    const Imath::V3i r = h.typedAttribute<Imf::V3iAttribute>("aofield.res").value();
    f.res = {r.x, r.y, r.z};
    for (int c = 0; c < 3; ++c)
      if (f.res[c] < 1 || f.res[c] > kMaxFieldRes)
        throw Error(path.string() + ": field resolution out of range");
    const Imath::V3d mn = h.typedAttribute<Imf::V3dAttribute>("aofield.boxMin").value();
    const Imath::V3d mx = h.typedAttribute<Imf::V3dAttribute>("aofield.boxMax").value();
    f.box = {{mn.x, mn.y, mn.z}, {mx.x, mx.y, mx.z}};
    if (f.box.empty()) throw Error(path.string() + ": the field box is empty");
    f.cube = h.typedAttribute<Imf::IntAttribute>("aofield.cube").value();
    auto b = parseBoundary(h.typedAttribute<Imf::StringAttribute>("aofield.boundary").value());
    if (!b) throw Error(path.string() + ": unknown boundary mode");
    f.boundary = *b;
    if (const auto* s = h.findTypedAttribute<Imf::FloatAttribute>("aofield.shellMaxA"))
      f.shellMaxA = s->value();
    if (const auto* m = h.findTypedAttribute<Imf::StringAttribute>("aofield.method"))
      f.method = m->value();
    const Imath::Box2i dw = h.dataWindow();
    const int width = dw.max.x - dw.min.x + 1, height = dw.max.y - dw.min.y + 1;
    if (width != f.res.x || height != f.res.y * f.res.z)
      throw Error(path.string() + ": image size does not match the field resolution");
    std::vector<float> planes[4];
    Imf::FrameBuffer fb;
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c) {
      if (!h.channels().findChannel(names[c]))
        throw Error(path.string() + ": missing channel " + names[c]);
      planes[c].assign(f.voxelCount(), 0.0f);
      fb.insert(names[c], floatSlice(planes[c].data(), width, dw));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    f.voxels.resize(f.voxelCount());
    for (size_t i = 0; i < f.voxelCount(); ++i) {
      for (int c = 0; c < 4; ++c)
        f.voxels[i][c] = std::isfinite(planes[c][i]) ? planes[c][i] : 0.0f;
      f.voxels[i].w = std::clamp(f.voxels[i].w, 0.0f, 1.0f);
    }
    return f;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path.string() + ": cannot read EXR: " + e.what());
  }
}

}  // namespace aof
