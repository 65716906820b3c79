// The lossless float form of a decal: an OpenEXR image, one texel per pixel.
#include <ImfChannelList.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>

#include <cmath>

#include "base/atomic_file.h"
#include "base/decal.h"
#include "base/error.h"
#include "base/exr_slice.h"
#include "base/gbuffer.h"

namespace aof {
namespace {

const char* const kChannels[4] = {"R", "G", "B", "A"};

Imath::V3d toImath(const glm::dvec3& v) {
  return {v.x, v.y, v.z};
}
glm::dvec3 toGlm(const Imath::V3d& v) {
  return {v.x, v.y, v.z};
}

}  // namespace

void writeDecalExr(const DecalImage& d, const std::filesystem::path& path) {
  Imf::Header header(d.res.x, d.res.y);
  header.compression() = Imf::ZIP_COMPRESSION;
  for (const char* c : kChannels) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
  header.insert("aodecal.version", Imf::IntAttribute(kDecalFormatVersion));
  header.insert("aodecal.res", Imf::V2iAttribute(Imath::V2i(d.res.x, d.res.y)));
  header.insert("aodecal.origin", Imf::V3dAttribute(toImath(d.frame.origin)));
  header.insert("aodecal.u", Imf::V3dAttribute(toImath(d.frame.u)));
  header.insert("aodecal.v", Imf::V3dAttribute(toImath(d.frame.v)));
  header.insert("aodecal.n", Imf::V3dAttribute(toImath(d.frame.n)));
  header.insert("aodecal.boundary", Imf::StringAttribute(std::string(toString(d.boundary))));
  header.insert("aodecal.edgeMax", Imf::FloatAttribute(d.edgeMax));
  header.insert("aodecal.method", Imf::StringAttribute(d.method));
  header.insert("aodecal.layers",
                Imf::StringAttribute("A: w = 0 (the plane), R: w = 0.25, G: w = 0.5, B: w = 0.75"));

  std::vector<float> planes[4];
  for (auto& p : planes) p.resize(d.texelCount());
  for (size_t i = 0; i < d.texelCount(); ++i)
    for (int k = 0; k < kDecalLayers; ++k) planes[kDecalLayerChannel[k]][i] = d.layers[i][k];
  Imf::FrameBuffer fb;
  for (int c = 0; c < 4; ++c)
    fb.insert(kChannels[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes[c].data()),
                                       sizeof(float), sizeof(float) * d.res.x));
  AtomicFile out(path);
  try {
    Imf::OutputFile file(out.temporaryPath().c_str(), header, 1);
    file.setFrameBuffer(fb);
    file.writePixels(d.res.y);
  } catch (const std::exception& e) {
    throw Error(path.string() + ": cannot write EXR: " + e.what());
  }
  out.commit();
}

DecalImage readDecalExr(const std::filesystem::path& path) {
  checkExrHeader(path);
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& h = file.header();
    for (const char* a : {"aodecal.version", "aodecal.res", "aodecal.origin", "aodecal.u",
                          "aodecal.v", "aodecal.n", "aodecal.boundary"})
      if (h.find(a) == h.end())
        throw Error(path.string() + ": not an aodecal EXR (no " + std::string(a) + ")");
    const int version = h.typedAttribute<Imf::IntAttribute>("aodecal.version").value();
    if (version != kDecalFormatVersion)
      throw Error(path.string() + ": aodecal EXR version " + std::to_string(version) +
                  " is not supported");
    DecalImage d;
    const Imath::V2i r = h.typedAttribute<Imf::V2iAttribute>("aodecal.res").value();
    d.res = {r.x, r.y};
    for (int c = 0; c < 2; ++c)
      if (d.res[c] < kMinDecalRes || d.res[c] > kMaxDecalRes)
        throw Error(path.string() + ": decal resolution out of range");
    d.frame.origin = toGlm(h.typedAttribute<Imf::V3dAttribute>("aodecal.origin").value());
    d.frame.u = toGlm(h.typedAttribute<Imf::V3dAttribute>("aodecal.u").value());
    d.frame.v = toGlm(h.typedAttribute<Imf::V3dAttribute>("aodecal.v").value());
    d.frame.n = toGlm(h.typedAttribute<Imf::V3dAttribute>("aodecal.n").value());
    const double volume = glm::dot(glm::cross(d.frame.u, d.frame.v), d.frame.n);
    if (!std::isfinite(volume) || volume == 0.0)
      throw Error(path.string() + ": the decal frame is degenerate");
    auto b = parseBoundary(h.typedAttribute<Imf::StringAttribute>("aodecal.boundary").value());
    if (!b) throw Error(path.string() + ": unknown boundary mode");
    d.boundary = *b;
    if (const auto* e = h.findTypedAttribute<Imf::FloatAttribute>("aodecal.edgeMax"))
      d.edgeMax = e->value();
    if (const auto* m = h.findTypedAttribute<Imf::StringAttribute>("aodecal.method"))
      d.method = m->value();
    const Imath::Box2i dw = h.dataWindow();
    const int width = dw.max.x - dw.min.x + 1, height = dw.max.y - dw.min.y + 1;
    if (width != d.res.x || height != d.res.y)
      throw Error(path.string() + ": image size does not match the decal resolution");
    std::vector<float> planes[4];
    Imf::FrameBuffer fb;
    for (int c = 0; c < 4; ++c) {
      if (!h.channels().findChannel(kChannels[c]))
        throw Error(path.string() + ": missing channel " + kChannels[c]);
      planes[c].assign(d.texelCount(), 0.0f);
      fb.insert(kChannels[c], floatSlice(planes[c].data(), width, dw));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    d.layers.resize(d.texelCount());
    for (size_t i = 0; i < d.texelCount(); ++i)
      for (int k = 0; k < kDecalLayers; ++k) {
        const float v = planes[kDecalLayerChannel[k]][i];
        d.layers[i][k] = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
      }
    return d;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path.string() + ": cannot read EXR: " + e.what());
  }
}

}  // namespace aof
