#include "base/field.h"

#include <cmath>
#include <cstring>
#include <fstream>

#include "base/atomic_file.h"
#include "base/binary_io.h"
#include "base/error.h"

namespace aof {

std::string_view toString(Boundary b) {
  switch (b) {
    case Boundary::Fade:
      return "fade";
    case Boundary::Max:
      return "max";
    case Boundary::None:
      return "none";
  }
  return "fade";
}

std::optional<Boundary> parseBoundary(std::string_view s) {
  if (s == "fade") return Boundary::Fade;
  if (s == "max") return Boundary::Max;
  if (s == "none") return Boundary::None;
  return std::nullopt;
}

uint32_t runtimeRowPitch(int resX) {
  return (static_cast<uint32_t>(resX) * 4 + 15) / 16 * 16;
}

RuntimeField toRuntime(const FieldVolume& f) {
  RuntimeField r;
  RuntimeFieldHeader& h = r.header;
  h.res = f.res;
  h.rowPitch = runtimeRowPitch(f.res.x);
  h.slicePitch = h.rowPitch * static_cast<uint32_t>(f.res.y);
  h.cube = static_cast<uint32_t>(f.cube);
  h.boundary = f.boundary;
  h.boxMin = glm::vec3(f.box.min);
  h.boxMax = glm::vec3(f.box.max);
  r.texels.assign(static_cast<size_t>(h.slicePitch) * f.res.z, 0);
  for (int z = 0; z < f.res.z; ++z)
    for (int y = 0; y < f.res.y; ++y)
      for (int x = 0; x < f.res.x; ++x) {
        const glm::vec4& v = f.voxels[f.index(x, y, z)];
        uint8_t* t = r.texel(x, y, z);
        for (int c = 0; c < 3; ++c) t[c] = unorm8(v[c] * 0.5f + 0.5f);
        t[3] = unorm8(v.w);
      }
  return r;
}

std::vector<std::byte> encodeRuntimeField(const RuntimeField& f) {
  const RuntimeFieldHeader& h = f.header;
  std::vector<std::byte> out(RuntimeFieldHeader::kHeaderBytes + f.texels.size(), std::byte{0});
  std::memcpy(out.data(), RuntimeFieldHeader::kMagic, 8);
  putLE<uint32_t>(out, 8, kFieldFormatVersion);
  putLE<uint32_t>(out, 12, RuntimeFieldHeader::kHeaderBytes);
  putLE<uint32_t>(out, 16, static_cast<uint32_t>(h.res.x));
  putLE<uint32_t>(out, 20, static_cast<uint32_t>(h.res.y));
  putLE<uint32_t>(out, 24, static_cast<uint32_t>(h.res.z));
  putLE<uint32_t>(out, 28, h.rowPitch);
  putLE<uint32_t>(out, 32, h.slicePitch);
  putLE<uint32_t>(out, 36, h.cube);
  putLE<uint32_t>(out, 40, static_cast<uint32_t>(h.boundary));
  putLE<uint32_t>(out, 44, 0);
  for (int c = 0; c < 3; ++c) putLE<float>(out, 48 + 4 * c, h.boxMin[c]);
  for (int c = 0; c < 3; ++c) putLE<float>(out, 60 + 4 * c, h.boxMax[c]);
  putLE<uint64_t>(out, 72, f.texels.size());
  std::memcpy(out.data() + RuntimeFieldHeader::kHeaderBytes, f.texels.data(), f.texels.size());
  return out;
}

RuntimeField decodeRuntimeField(std::span<const std::byte> in, const std::string& name) {
  auto bad = [&](const std::string& what) {
    return Error(name + ": not a valid .aofield file: " + what);
  };
  if (in.size() < RuntimeFieldHeader::kHeaderBytes) throw bad("shorter than its header");
  if (std::memcmp(in.data(), RuntimeFieldHeader::kMagic, 8) != 0) throw bad("bad magic");
  if (getLE<uint32_t>(in, 8) != static_cast<uint32_t>(kFieldFormatVersion))
    throw bad("format version " + std::to_string(getLE<uint32_t>(in, 8)) + " is not supported");
  if (getLE<uint32_t>(in, 12) != RuntimeFieldHeader::kHeaderBytes)
    throw bad("unexpected header size");
  RuntimeField f;
  RuntimeFieldHeader& h = f.header;
  h.res = {static_cast<int>(getLE<uint32_t>(in, 16)), static_cast<int>(getLE<uint32_t>(in, 20)),
           static_cast<int>(getLE<uint32_t>(in, 24))};
  for (int c = 0; c < 3; ++c)
    if (h.res[c] < 1 || h.res[c] > kMaxFieldRes) throw bad("resolution out of range");
  h.rowPitch = getLE<uint32_t>(in, 28);
  h.slicePitch = getLE<uint32_t>(in, 32);
  if (h.rowPitch != runtimeRowPitch(h.res.x) ||
      h.slicePitch != h.rowPitch * static_cast<uint32_t>(h.res.y))
    throw bad("inconsistent row or slice pitch");
  h.cube = getLE<uint32_t>(in, 36);
  const uint32_t b = getLE<uint32_t>(in, 40);
  if (b > 2) throw bad("unknown boundary mode");
  h.boundary = static_cast<Boundary>(b);
  for (int c = 0; c < 3; ++c) {
    h.boxMin[c] = getLE<float>(in, 48 + 4 * c);
    h.boxMax[c] = getLE<float>(in, 60 + 4 * c);
    if (!std::isfinite(h.boxMin[c]) || !std::isfinite(h.boxMax[c]) || !(h.boxMax[c] > h.boxMin[c]))
      throw bad("the box is empty or not finite");
  }
  const uint64_t bytes = getLE<uint64_t>(in, 72);
  if (bytes != static_cast<uint64_t>(h.slicePitch) * h.res.z)
    throw bad("payload size does not match the resolution");
  if (in.size() != RuntimeFieldHeader::kHeaderBytes + bytes)
    throw bad("file size does not match its header");
  f.texels.resize(bytes);
  std::memcpy(f.texels.data(), in.data() + RuntimeFieldHeader::kHeaderBytes, bytes);
  return f;
}

void writeRuntimeField(const RuntimeField& f, const std::filesystem::path& path) {
  writeFileAtomically(path, encodeRuntimeField(f));
}

RuntimeField readRuntimeField(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open file (" + std::strerror(errno) + ")");
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return decodeRuntimeField(std::as_bytes(std::span(bytes.data(), bytes.size())), path.string());
}

}  // namespace aof
