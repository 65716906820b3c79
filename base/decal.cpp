#include "base/decal.h"

#include <squish.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "base/atomic_file.h"
#include "base/binary_io.h"
#include "base/error.h"

namespace aof {
namespace {

constexpr int kSquishFlags = squish::kDxt5 | squish::kColourIterativeClusterFit;

}  // namespace

glm::dmat4 DecalFrame::objectFromDecal() const {
  return glm::dmat4(glm::dvec4(u, 0.0), glm::dvec4(v, 0.0), glm::dvec4(n, 0.0),
                    glm::dvec4(origin, 1.0));
}

DecalFrame RuntimeDecalHeader::frame() const {
  return {glm::dvec3(origin), glm::dvec3(u), glm::dvec3(v), glm::dvec3(n)};
}

RuntimeDecal toRuntime(const DecalImage& d) {
  RuntimeDecal r;
  RuntimeDecalHeader& h = r.header;
  h.res = d.res;
  h.blocks = (d.res + 3) / 4;
  h.boundary = d.boundary;
  h.origin = glm::vec3(d.frame.origin);
  h.u = glm::vec3(d.frame.u);
  h.v = glm::vec3(d.frame.v);
  h.n = glm::vec3(d.frame.n);
  // Pad to whole blocks by repeating the edge texels, so a partial block encodes no
  // texels the decal does not have.
  const int pw = h.blocks.x * 4, ph = h.blocks.y * 4;
  std::vector<uint8_t> rgba(static_cast<size_t>(pw) * ph * 4);
  for (int y = 0; y < ph; ++y)
    for (int x = 0; x < pw; ++x) {
      const glm::vec4& t = d.layers[d.index(std::min(x, d.res.x - 1), std::min(y, d.res.y - 1))];
      uint8_t* out = &rgba[(static_cast<size_t>(y) * pw + x) * 4];
      for (int k = 0; k < kDecalLayers; ++k) out[kDecalLayerChannel[k]] = unorm8(t[k]);
    }
  r.blocks.resize(static_cast<size_t>(h.blocks.x) * h.blocks.y * RuntimeDecalHeader::kBlockBytes);
  float uniform[3] = {1.0f, 1.0f, 1.0f};
  squish::CompressImage(rgba.data(), pw, ph, r.blocks.data(), kSquishFlags, uniform);
  return r;
}

std::vector<glm::u8vec4> decodeDecalTexels(const RuntimeDecal& d) {
  const RuntimeDecalHeader& h = d.header;
  const int pw = h.blocks.x * 4, ph = h.blocks.y * 4;
  std::vector<uint8_t> rgba(static_cast<size_t>(pw) * ph * 4);
  squish::DecompressImage(rgba.data(), pw, ph, d.blocks.data(), squish::kDxt5);
  std::vector<glm::u8vec4> out(static_cast<size_t>(h.res.x) * h.res.y);
  for (int y = 0; y < h.res.y; ++y)
    for (int x = 0; x < h.res.x; ++x) {
      const uint8_t* p = &rgba[(static_cast<size_t>(y) * pw + x) * 4];
      out[static_cast<size_t>(y) * h.res.x + x] = glm::u8vec4(p[0], p[1], p[2], p[3]);
    }
  return out;
}

std::vector<std::byte> encodeRuntimeDecal(const RuntimeDecal& d) {
  const RuntimeDecalHeader& h = d.header;
  std::vector<std::byte> out(RuntimeDecalHeader::kHeaderBytes + d.blocks.size(), std::byte{0});
  std::memcpy(out.data(), RuntimeDecalHeader::kMagic, 8);
  putLE<uint32_t>(out, 8, kDecalFormatVersion);
  putLE<uint32_t>(out, 12, RuntimeDecalHeader::kHeaderBytes);
  putLE<uint32_t>(out, 16, static_cast<uint32_t>(h.res.x));
  putLE<uint32_t>(out, 20, static_cast<uint32_t>(h.res.y));
  putLE<uint32_t>(out, 24, static_cast<uint32_t>(h.blocks.x));
  putLE<uint32_t>(out, 28, static_cast<uint32_t>(h.blocks.y));
  putLE<uint32_t>(out, 32, static_cast<uint32_t>(h.boundary));
  putLE<uint32_t>(out, 36, kDecalLayers);
  const glm::vec3* vectors[4] = {&h.origin, &h.u, &h.v, &h.n};
  for (int k = 0; k < 4; ++k)
    for (int c = 0; c < 3; ++c) putLE<float>(out, 40 + 12 * k + 4 * c, (*vectors[k])[c]);
  putLE<uint64_t>(out, 88, d.blocks.size());
  std::memcpy(out.data() + RuntimeDecalHeader::kHeaderBytes, d.blocks.data(), d.blocks.size());
  return out;
}

RuntimeDecal decodeRuntimeDecal(std::span<const std::byte> in, const std::string& name) {
  auto bad = [&](const std::string& what) {
    return Error(name + ": not a valid .aodecal file: " + what);
  };
  if (in.size() < RuntimeDecalHeader::kHeaderBytes) throw bad("shorter than its header");
  if (std::memcmp(in.data(), RuntimeDecalHeader::kMagic, 8) != 0) throw bad("bad magic");
  if (getLE<uint32_t>(in, 8) != static_cast<uint32_t>(kDecalFormatVersion))
    throw bad("format version " + std::to_string(getLE<uint32_t>(in, 8)) + " is not supported");
  if (getLE<uint32_t>(in, 12) != RuntimeDecalHeader::kHeaderBytes)
    throw bad("unexpected header size");
  RuntimeDecal d;
  RuntimeDecalHeader& h = d.header;
  const uint32_t rx = getLE<uint32_t>(in, 16), ry = getLE<uint32_t>(in, 20);
  if (rx < kMinDecalRes || rx > kMaxDecalRes || ry < kMinDecalRes || ry > kMaxDecalRes)
    throw bad("resolution out of range");
  h.res = {static_cast<int>(rx), static_cast<int>(ry)};
  h.blocks = {static_cast<int>(getLE<uint32_t>(in, 24)), static_cast<int>(getLE<uint32_t>(in, 28))};
  if (h.blocks != (h.res + 3) / 4) throw bad("block counts do not match the resolution");
  const uint32_t b = getLE<uint32_t>(in, 32);
  if (b > 2) throw bad("unknown boundary mode");
  h.boundary = static_cast<Boundary>(b);
  if (getLE<uint32_t>(in, 36) != static_cast<uint32_t>(kDecalLayers))
    throw bad("unexpected layer count");
  glm::vec3* vectors[4] = {&h.origin, &h.u, &h.v, &h.n};
  for (int k = 0; k < 4; ++k)
    for (int c = 0; c < 3; ++c) {
      (*vectors[k])[c] = getLE<float>(in, 40 + 12 * k + 4 * c);
      if (!std::isfinite((*vectors[k])[c])) throw bad("the decal frame is not finite");
    }
  const glm::dvec3 u(h.u), v(h.v), n(h.n);
  if (!(std::abs(glm::dot(glm::cross(u, v), n)) > 0.0)) throw bad("the decal frame is degenerate");
  const uint64_t bytes = getLE<uint64_t>(in, 88);
  if (bytes != static_cast<uint64_t>(h.blocks.x) * h.blocks.y * RuntimeDecalHeader::kBlockBytes)
    throw bad("payload size does not match the resolution");
  if (in.size() != RuntimeDecalHeader::kHeaderBytes + bytes)
    throw bad("file size does not match its header");
  d.blocks.resize(bytes);
  std::memcpy(d.blocks.data(), in.data() + RuntimeDecalHeader::kHeaderBytes, bytes);
  return d;
}

void writeRuntimeDecal(const RuntimeDecal& d, const std::filesystem::path& path) {
  writeFileAtomically(path, encodeRuntimeDecal(d));
}

RuntimeDecal readRuntimeDecal(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open file (" + std::strerror(errno) + ")");
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return decodeRuntimeDecal(std::as_bytes(std::span(bytes.data(), bytes.size())), path.string());
}

}  // namespace aof
