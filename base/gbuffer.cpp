#include "base/gbuffer.h"

#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfMatrixAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <stb/stb_image_write.h>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/exr_slice.h"

namespace aof {
namespace {

Imath::M44d toImath(const glm::dmat4& m) {
  // Imath is row-vector (p * M); glm is column-vector (M * p): the same numbers, transposed.
  Imath::M44d r;
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) r[c][row] = m[c][row];
  return r;
}
glm::dmat4 fromImath(const Imath::M44d& r) {
  glm::dmat4 m;
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) m[c][row] = r[c][row];
  return m;
}

void writeImage(const std::filesystem::path& path, Imf::Header& header, Imf::FrameBuffer& fb,
                int height) {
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

}  // namespace

namespace {

// The byte size of the OpenEXR attribute types with a fixed size, or -1.
int fixedAttributeSize(const std::string& type) {
  static const std::pair<const char*, int> kSizes[] = {{"box2i", 16},
                                                       {"box2f", 16},
                                                       {"compression", 1},
                                                       {"chromaticities", 32},
                                                       {"deepImageState", 1},
                                                       {"double", 8},
                                                       {"envmap", 1},
                                                       {"float", 4},
                                                       {"int", 4},
                                                       {"keycode", 28},
                                                       {"lineOrder", 1},
                                                       {"m33f", 36},
                                                       {"m33d", 72},
                                                       {"m44f", 64},
                                                       {"m44d", 128},
                                                       {"rational", 8},
                                                       {"tiledesc", 9},
                                                       {"timecode", 8},
                                                       {"v2i", 8},
                                                       {"v2f", 8},
                                                       {"v2d", 16},
                                                       {"v3i", 12},
                                                       {"v3f", 12},
                                                       {"v3d", 24}};
  for (const auto& [name, bytes] : kSizes)
    if (type == name) return bytes;
  return -1;
}

// Why a value of one of the OpenEXR 3.1 types whose reader parses the value's structure, not
// its size field, would not end exactly at its size (which desynchronises that reader from the
// header: a fuzzer found a channel list ending early make it read the next bytes as an
// attribute claiming gigabytes), or allocate what the value claims; empty when it is sound.
// Other types are read as exactly `size` bytes.  For a sound channel list, *pixelBytes is the
// bytes of a pixel over its channels (UINT and FLOAT 4, HALF 2).
std::string structuredValueProblem(const std::string& type, const std::vector<unsigned char>& v,
                                   int64_t* pixelBytes) {
  auto int32At = [&](size_t at) {
    return static_cast<int32_t>(v[at] | v[at + 1] << 8 | v[at + 2] << 16 |
                                uint32_t{v[at + 3]} << 24);
  };
  if (type == "chlist") {  // {name NUL, int type, uchar pLinear, 3 reserved, int x, int y}*, NUL
    int64_t bytes = 0;
    for (size_t at = 0;;) {
      size_t end = at;
      while (end < v.size() && v[end] != 0) ++end;
      if (end == v.size()) return "a channel list that does not end within its size";
      if (end - at > 255) return "a channel name longer than 255 characters";
      if (end == at) {
        if (end + 1 != v.size()) return "a channel list that ends before its size";
        *pixelBytes = bytes;
        return "";
      }
      at = end + 1 + 16;
      if (at > v.size()) return "a channel list that does not end within its size";
      bytes += v[end + 1] == 1 ? 2 : 4;  // the pixel type's low byte: 0 UINT, 1 HALF, 2 FLOAT
    }
  }
  if (type == "stringvector") {  // {int length, length bytes}*
    for (size_t at = 0; at < v.size();) {
      if (v.size() - at < 4) return "a string vector that does not end at its size";
      const int32_t length = int32At(at);
      if (length < 0 || static_cast<size_t>(length) > v.size() - at - 4)
        return "a string vector element that does not fit in its size";
      at += 4 + static_cast<size_t>(length);
    }
    return "";
  }
  if (type == "preview") {  // uint width, uint height, width x height RGBA bytes
    if (v.size() < 8) return "a preview image shorter than its dimensions";
    const uint64_t w = static_cast<uint32_t>(int32At(0)), h = static_cast<uint32_t>(int32At(4));
    const uint64_t pixels = (v.size() - 8) / 4;  // w * h must be this, and not wrap on the way
    if ((w > 0 && h > pixels / w) || w * h * 4 + 8 != v.size())
      return "a preview image whose pixels are not its size";
    return "";
  }
  if (type == "floatvector" && v.size() % 4 != 0) return "a float vector of a partial float";
  return "";
}

}  // namespace

void checkExrHeader(const std::filesystem::path& path) {
  auto bad = [&](const std::string& what) {
    return Error(path.string() + ": not a valid EXR file: " + what);
  };
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open file (" + std::strerror(errno) + ")");
  std::error_code ec;
  const uint64_t fileSize = std::filesystem::file_size(path, ec);
  if (ec) throw Error(path.string() + ": cannot read its size");
  unsigned char head[8];
  if (!in.read(reinterpret_cast<char*>(head), 8)) throw bad("shorter than its header");
  if (head[0] != 0x76 || head[1] != 0x2f || head[2] != 0x31 || head[3] != 0x01)
    throw bad("bad magic number");
  const bool multipart = (head[5] & 0x10) != 0;  // version flags: bit 12 = multi-part
  uint64_t pos = 8;
  auto readString = [&](std::string& s) {  // NUL-terminated, at most 255 characters
    s.clear();
    for (char c; in.get(c);) {
      ++pos;
      if (c == '\0') return;
      if (s.size() >= 255) throw bad("an attribute name is too long");
      s += c;
    }
    throw bad("the header is truncated");
  };
  for (int part = 0;; ++part) {
    std::string name, type;
    int attributes = 0;
    // What OpenEXR sizes its buffers by: the data window, the bytes of a pixel over the
    // channels, the scan lines per chunk of the compression, and the tile size if tiled.
    int64_t width = 0, height = 0, pixelBytes = 0, linesPerChunk = 1, tileWidth = 0, tileHeight = 0;
    for (;; ++attributes) {
      readString(name);
      if (name.empty()) break;  // the end of this header
      readString(type);
      unsigned char sz[4];
      if (!in.read(reinterpret_cast<char*>(sz), 4)) throw bad("the header is truncated");
      pos += 4;
      const int32_t size =
          static_cast<int32_t>(sz[0] | sz[1] << 8 | sz[2] << 16 | uint32_t{sz[3]} << 24);
      if (size < 0 || static_cast<uint64_t>(size) > fileSize - pos)
        throw bad("attribute '" + name + "' claims " + std::to_string(size) +
                  " bytes, more than the file holds");
      // OpenEXR 3.1 reads a known fixed-size type's bytes whatever the size field says, so a
      // wrong size would desynchronise its parse from this one (and let a garbage "size" past
      // this check: a fuzzer found a 1.6 GB allocation that way).
      if (const int fixed = fixedAttributeSize(type); fixed >= 0 && size != fixed)
        throw bad("attribute '" + name + "' of type " + type + " has " + std::to_string(size) +
                  " bytes, not " + std::to_string(fixed));
      if (name == "dataWindow") {
        if (type != "box2i" || size != 16) throw bad("the data window is not a box2i");
        int32_t v[4];
        if (!in.read(reinterpret_cast<char*>(v), 16)) throw bad("the header is truncated");
        const int64_t w = int64_t{v[2]} - v[0] + 1, h = int64_t{v[3]} - v[1] + 1;
        if (w < 1 || h < 1) throw bad("the data window is empty");
        if (w > kMaxExrPixels || h > kMaxExrPixels || w * h > kMaxExrPixels)  // no overflow
          throw bad("the image is " + std::to_string(w) + "x" + std::to_string(h) +
                    ", larger than " + std::to_string(kMaxExrPixels) + " pixels");
        width = w;
        height = h;
      } else if (type == "compression" || type == "tiledesc") {
        unsigned char v[9];
        if (!in.read(reinterpret_cast<char*>(v), size)) throw bad("the header is truncated");
        if (type == "compression") {
          // NO, RLE, ZIPS: 1 line; ZIP, PXR24: 16; PIZ, B44, B44A, DWAA: 32; DWAB: 256.
          static constexpr int kLines[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
          if (v[0] >= std::size(kLines)) throw bad("an unknown compression");
          linesPerChunk = kLines[v[0]];
        } else {
          tileWidth = static_cast<uint32_t>(v[0] | v[1] << 8 | v[2] << 16 | uint32_t{v[3]} << 24);
          tileHeight = static_cast<uint32_t>(v[4] | v[5] << 8 | v[6] << 16 | uint32_t{v[7]} << 24);
          if (tileWidth < 1 || tileHeight < 1) throw bad("an empty tile size");
        }
      } else if (type == "chlist" || type == "stringvector" || type == "preview" ||
                 type == "floatvector") {
        std::vector<unsigned char> value(static_cast<size_t>(size));
        if (!in.read(reinterpret_cast<char*>(value.data()), size))
          throw bad("the header is truncated");
        if (const std::string problem = structuredValueProblem(type, value, &pixelBytes);
            !problem.empty())
          throw bad("attribute '" + name + "' of type " + type + " is " + problem);
      } else {
        in.seekg(size, std::ios::cur);
      }
      pos += static_cast<uint64_t>(size);
    }
    if (attributes > 0 && width > 0) {
      // A chunk's buffer, and its offset table: 8 bytes a chunk, in the file after the header.
      const bool tiled = tileWidth > 0;
      const int64_t chunkWidth = tiled ? std::min(tileWidth, width) : width;
      const int64_t chunkHeight = tiled ? std::min(tileHeight, height) : linesPerChunk;
      // In double: a channel list as long as a huge file could make the product overflow.
      if (static_cast<double>(chunkWidth * chunkHeight) *
              static_cast<double>(std::max<int64_t>(pixelBytes, 1)) >
          static_cast<double>(kMaxExrChunkBytes))
        throw bad("a chunk of " + std::to_string(chunkWidth) + "x" + std::to_string(chunkHeight) +
                  " pixels of " + std::to_string(pixelBytes) + " bytes is larger than " +
                  std::to_string(kMaxExrChunkBytes) + " bytes");
      const int64_t chunks =
          tiled ? ((width + tileWidth - 1) / tileWidth) * ((height + tileHeight - 1) / tileHeight)
                : (height + linesPerChunk - 1) / linesPerChunk;
      if (static_cast<uint64_t>(chunks) * 8 > fileSize - pos)
        throw bad("its " + std::to_string(chunks) +
                  " chunks' offsets need more bytes than the file holds");
    }
    if (!multipart) break;
    if (attributes == 0) break;  // an empty header ends a multi-part file's header list
    if (part > 1024) throw bad("too many parts");
  }
}

void GBuffer::write(const std::filesystem::path& path) const {
  const int w = width(), h = height();
  Imf::Header header(w, h);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
  for (const char* c : {"N.X", "N.Y", "N.Z"}) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
  header.channels().insert("objectId", Imf::Channel(Imf::UINT));
  const glm::dmat4 worldToCam = camera.worldToCamera();
  Imf::addWorldToCamera(header, Imath::M44f(toImath(worldToCam)));
  Imf::addWorldToNDC(header, Imath::M44f(toImath(camera.projection(0.01, 1000.0) * worldToCam)));
  header.insert("aofield.gbufferVersion", Imf::IntAttribute(kGBufferVersion));
  header.insert("aofield.cameraToWorld", Imf::M44dAttribute(toImath(camera.cameraToWorld)));
  header.insert("aofield.yfov", Imf::DoubleAttribute(camera.yfov));
  header.insert("aofield.size", Imf::V2iAttribute(Imath::V2i(w, h)));
  header.insert("aofield.sceneSha256", Imf::StringAttribute(sceneHash));
  header.insert("aofield.depth", Imf::StringAttribute("view depth along -Z; +inf on background"));

  std::vector<float> n[3];
  for (int c = 0; c < 3; ++c) {
    n[c].resize(pixels());
    for (size_t i = 0; i < pixels(); ++i) n[c][i] = normal[i][c];
  }
  std::vector<float> z = depth;
  std::vector<uint32_t> id = objectId;
  Imf::FrameBuffer fb;
  const Imath::Box2i dw = header.dataWindow();
  fb.insert("Z", floatSlice(z.data(), w, dw));
  fb.insert("N.X", floatSlice(n[0].data(), w, dw));
  fb.insert("N.Y", floatSlice(n[1].data(), w, dw));
  fb.insert("N.Z", floatSlice(n[2].data(), w, dw));
  fb.insert("objectId", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(id.data()), 4,
                                   4 * static_cast<size_t>(w)));
  writeImage(path, header, fb, h);
}

GBuffer GBuffer::read(const std::filesystem::path& path) {
  checkExrHeader(path);
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& h = file.header();
    for (const char* a :
         {"aofield.gbufferVersion", "aofield.cameraToWorld", "aofield.yfov", "aofield.size"})
      if (h.find(a) == h.end())
        throw Error(path.string() + ": not an aofield G-buffer (its header has no " +
                    std::string(a) + ")");
    if (h.typedAttribute<Imf::IntAttribute>("aofield.gbufferVersion").value() != kGBufferVersion)
      throw Error(path.string() + ": unsupported G-buffer version");
    const Imath::Box2i dw = h.dataWindow();
    const int w = dw.max.x - dw.min.x + 1, ht = dw.max.y - dw.min.y + 1;
    const Imath::V2i size = h.typedAttribute<Imf::V2iAttribute>("aofield.size").value();
    if (size.x != w || size.y != ht)
      throw Error(path.string() + ": the image is " + std::to_string(w) + "x" + std::to_string(ht) +
                  " but its header says " + std::to_string(size.x) + "x" + std::to_string(size.y));
    for (const char* c : {"Z", "N.X", "N.Y", "N.Z", "objectId"})
      if (!h.channels().findChannel(c))
        throw Error(path.string() + ": G-buffer has no channel " + std::string(c));
    GBuffer g;
    g.camera.width = w;
    g.camera.height = ht;
    g.camera.cameraToWorld =
        fromImath(h.typedAttribute<Imf::M44dAttribute>("aofield.cameraToWorld").value());
    g.camera.yfov = h.typedAttribute<Imf::DoubleAttribute>("aofield.yfov").value();
    if (!(g.camera.yfov > 0 && g.camera.yfov < 3.14159))
      throw Error(path.string() + ": bad field of view in header");
    if (const auto* s = h.findTypedAttribute<Imf::StringAttribute>("aofield.sceneSha256"))
      g.sceneHash = s->value();
    const size_t n = static_cast<size_t>(w) * ht;
    g.depth.assign(n, 0.0f);
    std::vector<float> nc[3];
    for (auto& c : nc) c.assign(n, 0.0f);
    g.objectId.assign(n, kBackground);
    Imf::FrameBuffer fb;
    fb.insert("Z", floatSlice(g.depth.data(), w, dw));
    fb.insert("N.X", floatSlice(nc[0].data(), w, dw));
    fb.insert("N.Y", floatSlice(nc[1].data(), w, dw));
    fb.insert("N.Z", floatSlice(nc[2].data(), w, dw));
    char* idBase = reinterpret_cast<char*>(g.objectId.data()) -
                   (static_cast<ptrdiff_t>(dw.min.x) + static_cast<ptrdiff_t>(dw.min.y) * w) * 4;
    fb.insert("objectId", Imf::Slice(Imf::UINT, idBase, 4, 4 * static_cast<size_t>(w)));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    g.normal.resize(n);
    for (size_t i = 0; i < n; ++i) g.normal[i] = {nc[0][i], nc[1][i], nc[2][i]};
    return g;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path.string() + ": cannot read G-buffer EXR: " + e.what());
  }
}

void AoImage::write(const std::filesystem::path& path) const {
  Imf::Header header(width, height);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.channels().insert("AO", Imf::Channel(Imf::FLOAT));
  header.channels().insert("valid", Imf::Channel(Imf::FLOAT));
  if (!stdErr.empty()) header.channels().insert("AOStdErr", Imf::Channel(Imf::FLOAT));
  const Imath::Box2i dw = header.dataWindow();
  std::vector<float> a = ao, v = valid, e = stdErr;
  Imf::FrameBuffer fb;
  fb.insert("AO", floatSlice(a.data(), width, dw));
  fb.insert("valid", floatSlice(v.data(), width, dw));
  if (!e.empty()) fb.insert("AOStdErr", floatSlice(e.data(), width, dw));
  writeImage(path, header, fb, height);
}

void AoImage::writePng(const std::filesystem::path& path) const {
  std::vector<unsigned char> grey(ao.size());
  for (size_t i = 0; i < ao.size(); ++i) {
    const float v = std::isfinite(ao[i]) ? std::clamp(ao[i], 0.0f, 1.0f) : 0.0f;
    grey[i] = static_cast<unsigned char>(std::lround(v * 255.0f));
  }
  std::vector<std::byte> png;
  auto append = [](void* context, void* data, int size) {
    auto* out = static_cast<std::vector<std::byte>*>(context);
    const auto* bytes = static_cast<const std::byte*>(data);
    out->insert(out->end(), bytes, bytes + size);
  };
  if (!stbi_write_png_to_func(append, &png, width, height, 1, grey.data(), width))
    throw Error(path.string() + ": cannot encode PNG");
  writeFileAtomically(path, png);
}

AoImage AoImage::read(const std::filesystem::path& path) {
  checkExrHeader(path);
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& h = file.header();
    if (!h.channels().findChannel("AO")) throw Error(path.string() + ": has no channel AO");
    const Imath::Box2i dw = h.dataWindow();
    AoImage img;
    img.width = dw.max.x - dw.min.x + 1;
    img.height = dw.max.y - dw.min.y + 1;
    const size_t n = static_cast<size_t>(img.width) * img.height;
    img.ao.assign(n, std::numeric_limits<float>::quiet_NaN());
    img.valid.assign(n, 1.0f);
    Imf::FrameBuffer fb;
    fb.insert("AO", floatSlice(img.ao.data(), img.width, dw));
    if (h.channels().findChannel("valid"))
      fb.insert("valid", floatSlice(img.valid.data(), img.width, dw));
    if (h.channels().findChannel("AOStdErr")) {
      img.stdErr.assign(n, 0.0f);
      fb.insert("AOStdErr", floatSlice(img.stdErr.data(), img.width, dw));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return img;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path.string() + ": cannot read EXR: " + e.what());
  }
}

}  // namespace aof
