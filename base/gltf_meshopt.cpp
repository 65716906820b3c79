#include "base/gltf_meshopt.h"

#include <cstdint>
#include <cstring>
#include <limits>
#include <string_view>

#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/gltf_container.h"
#include "base/tinygltf_config.h"

namespace aof {
namespace {

using nlohmann::json;

constexpr const char* kExtension = "EXT_meshopt_compression";

class Decoder {
 public:
  Decoder(std::span<const std::byte> bytes, const std::string& displayName,
          const std::filesystem::path& baseDir, const BufferFileReader& readFile)
      : name_(displayName), baseDir_(baseDir), readFile_(readFile), sourceBytes_(bytes.size()) {
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    context_ = text.find(kExtension) == std::string_view::npos ? "glTF buffers" : kExtension;
    const GltfChunks chunks = gltfChunks(bytes, displayName);
    try {
      doc_ = json::parse(chunks.json);
    } catch (const json::exception& e) {
      throw Error(name_ + ": malformed glTF: " + e.what());
    }
    if (!doc_.is_object()) throw Error(name_ + ": malformed glTF: not a JSON object");
    glbBin_ = {reinterpret_cast<const unsigned char*>(chunks.bin.data()), chunks.bin.size()};
    hasGlbBin_ = chunks.hasBin;
  }

  size_t sourceBytes() const { return sourceBytes_; }

  bool usesExtension() const { return listsExtension(doc_, kExtension); }

  std::vector<unsigned char> decodedGlb() {
    json out = doc_;
    std::vector<unsigned char> bin;
    if (doc_.contains("bufferViews")) {
      const json& views = doc_["bufferViews"];
      if (!views.is_array()) fail("bufferViews is not an array");
      for (size_t i = 0; i < views.size(); ++i) {
        const json& view = views[i];
        const std::string who = "bufferView " + std::to_string(i);
        if (!view.is_object()) fail(who + " is not an object");
        while (bin.size() % 16 != 0) bin.push_back(0);
        decodedSoFar_ = bin.size();
        const std::vector<unsigned char> data = viewBytes(view, who);
        json& v = out["bufferViews"][i];
        v["buffer"] = 0;
        v["byteOffset"] = bin.size();
        if (v.contains("extensions") && v["extensions"].is_object()) {
          v["extensions"].erase(kExtension);
          if (v["extensions"].empty()) v.erase("extensions");
        }
        bin.insert(bin.end(), data.begin(), data.end());
      }
    }
    if (bin.empty()) bin.assign(4, 0);
    out["buffers"] = json::array({json{{"byteLength", bin.size()}}});
    unlistExtension(out, kExtension);
    return glbFile(out.dump(), bin, name_ + ": " + context_);
  }

 private:
  static constexpr size_t kMaxBin = std::numeric_limits<uint32_t>::max() / 2;  // GLB: 32 bits

  // Fails, before anything is allocated, unless a view of `length` more bytes fits. The views
  // of a real file hold its data once; views that read the same bytes again and again only
  // ask for memory.
  void checkRoom(size_t length) const {
    const size_t room = std::min(kMaxBin, 256 * sourceBytes_ + (size_t{1} << 20));
    if (decodedSoFar_ > room || length > room - decodedSoFar_)
      fail("decodes to more than 256 times the bytes of the file and its buffers");
  }

  [[noreturn]] void fail(const std::string& why) const {
    throw Error(name_ + ": " + context_ + ": " + why);
  }

  static std::optional<size_t> unsignedField(const json& o, const char* key) {
    if (!o.contains(key)) return std::nullopt;
    const json& v = o[key];
    if (v.is_number_unsigned()) return static_cast<size_t>(v.get<uint64_t>());
    if (v.is_number_integer() && v.get<int64_t>() >= 0)
      return static_cast<size_t>(v.get<int64_t>());
    return std::nullopt;
  }

  size_t required(const json& o, const char* key, const std::string& who) const {
    const std::optional<size_t> v = unsignedField(o, key);
    if (!v) fail(who + " has no valid " + key);
    return *v;
  }

  size_t optional(const json& o, const char* key, size_t fallback, const std::string& who) const {
    if (!o.contains(key)) return fallback;
    return required(o, key, who);
  }

  // The bytes buffer `index` holds, loaded on first use.
  std::span<const unsigned char> buffer(size_t index, const std::string& who) {
    if (!doc_.contains("buffers") || !doc_["buffers"].is_array() || index >= doc_["buffers"].size())
      fail(who + " names buffer " + std::to_string(index) + ", which does not exist");
    if (loaded_.size() < doc_["buffers"].size()) loaded_.resize(doc_["buffers"].size());
    if (loaded_[index]) return *loaded_[index];
    const json& b = doc_["buffers"][index];
    const std::string what = "buffer " + std::to_string(index);
    if (!b.is_object()) fail(what + " is not an object");
    if (!b.contains("uri")) {
      if (index == 0 && hasGlbBin_) return glbBin_;
      fail(who + " reads " + what +
           ", which has no data (a fallback buffer is only for "
           "compressed bufferViews)");
    }
    if (!b["uri"].is_string()) fail(what + " has a uri that is not a string");
    const std::string uri = b["uri"].get<std::string>();
    std::vector<unsigned char> data;
    if (uri.rfind("data:", 0) == 0) {
      // tinygltf's own decoder, so that the same data URIs read as in an uncompressed file.
      std::string mime;
      if (!tinygltf::DecodeDataURI(&data, mime, uri, 0, false))
        fail(what + " has a data URI that is not base64 data of a known type");
    } else {
      std::string err;
      const std::string path = (baseDir_ / percentDecoded(uri)).string();
      if (!readFile_(&data, &err, path)) fail(what + ": " + err.substr(0, err.find('\n')));
    }
    sourceBytes_ += data.size();
    loaded_[index] = std::move(data);
    return *loaded_[index];
  }

  std::span<const unsigned char> range(size_t bufferIndex, size_t offset, size_t length,
                                       const std::string& who) {
    const std::span<const unsigned char> data = buffer(bufferIndex, who);
    if (offset > data.size() || length > data.size() - offset)
      fail(who + " reads past the end of buffer " + std::to_string(bufferIndex));
    return data.subspan(offset, length);
  }

  std::vector<unsigned char> viewBytes(const json& view, const std::string& who) {
    const size_t byteLength = required(view, "byteLength", who);
    const bool compressed = view.contains("extensions") && view["extensions"].is_object() &&
                            view["extensions"].contains(kExtension);
    if (!compressed) {
      const std::span<const unsigned char> src = range(
          required(view, "buffer", who), optional(view, "byteOffset", 0, who), byteLength, who);
      checkRoom(src.size());
      return {src.begin(), src.end()};
    }
    const json& ext = view["extensions"][kExtension];
    if (!ext.is_object()) fail(who + "'s extension is not an object");
    const size_t stride = required(ext, "byteStride", who);
    const size_t count = required(ext, "count", who);
    const size_t length = required(ext, "byteLength", who);
    const std::string mode = ext.contains("mode") && ext["mode"].is_string()
                                 ? ext["mode"].get<std::string>()
                                 : std::string();
    const std::string filter = !ext.contains("filter")     ? std::string("NONE")
                               : ext["filter"].is_string() ? ext["filter"].get<std::string>()
                                                           : std::string();
    if (view.contains("byteStride") && unsignedField(view, "byteStride") != stride)
      fail(who + "'s byteStride differs from its extension's");
    if (stride == 0 || count > byteLength / stride || count * stride != byteLength)
      fail(who + "'s byteLength is not byteStride times count");
    // The codecs compress at best about 64:1 (an attribute block of zero deltas); a view that
    // claims far more is not a compressed file but a request for memory.
    if (byteLength / 256 > length + (1u << 12))
      fail(who + " decodes to more than 256 times its compressed size");
    const std::span<const unsigned char> src =
        range(required(ext, "buffer", who), optional(ext, "byteOffset", 0, who), length, who);
    checkRoom(byteLength);
    std::vector<unsigned char> out(byteLength);
    int rc = 0;
    if (mode == "ATTRIBUTES") {
      if (stride % 4 != 0 || stride > 256)
        fail(who + ": ATTRIBUTES needs a byteStride divisible by 4 and at most 256");
      if (filter == "OCTAHEDRAL" && stride != 4 && stride != 8)
        fail(who + ": the OCTAHEDRAL filter needs a byteStride of 4 or 8");
      if (filter == "QUATERNION" && stride != 8)
        fail(who + ": the QUATERNION filter needs a byteStride of 8");
      if (filter != "NONE" && filter != "OCTAHEDRAL" && filter != "QUATERNION" &&
          filter != "EXPONENTIAL")
        fail(who + " has the unknown filter '" + filter + "'");
      rc = meshopt_decodeVertexBuffer(out.data(), count, stride, src.data(), src.size());
      if (rc == 0 && filter == "OCTAHEDRAL") meshopt_decodeFilterOct(out.data(), count, stride);
      if (rc == 0 && filter == "QUATERNION") meshopt_decodeFilterQuat(out.data(), count, stride);
      if (rc == 0 && filter == "EXPONENTIAL") meshopt_decodeFilterExp(out.data(), count, stride);
    } else if (mode == "TRIANGLES" || mode == "INDICES") {
      if (stride != 2 && stride != 4) fail(who + ": " + mode + " needs a byteStride of 2 or 4");
      if (filter != "NONE") fail(who + ": " + mode + " takes no filter");
      if (mode == "TRIANGLES") {
        if (count % 3 != 0) fail(who + ": TRIANGLES needs a count divisible by 3");
        rc = meshopt_decodeIndexBuffer(out.data(), count, stride, src.data(), src.size());
      } else {
        rc = meshopt_decodeIndexSequence(out.data(), count, stride, src.data(), src.size());
      }
    } else {
      fail(who + " has the unknown mode '" + mode + "'");
    }
    if (rc != 0)
      fail(who + ": the compressed data is corrupt (meshoptimizer decoder returned " +
           std::to_string(rc) + ")");
    return out;
  }

  std::string name_;
  const char* context_;  // the extension, in errors, when the file uses it
  std::filesystem::path baseDir_;
  const BufferFileReader& readFile_;
  json doc_;
  std::span<const unsigned char> glbBin_;
  bool hasGlbBin_ = false;
  std::vector<std::optional<std::vector<unsigned char>>> loaded_;
  size_t sourceBytes_;       // the file's and every loaded buffer's
  size_t decodedSoFar_ = 0;  // the views before the one being decoded
};

}  // namespace

std::optional<std::vector<unsigned char>> decodeMeshoptCompression(
    std::span<const std::byte> bytes, const std::string& displayName,
    const std::filesystem::path& baseDir, const BufferFileReader& readFile) {
  // Most files never name the extension: they are not parsed twice.
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (text.find(kExtension) == std::string_view::npos) return std::nullopt;
  Decoder decoder(bytes, displayName, baseDir, readFile);
  if (!decoder.usesExtension()) return std::nullopt;
  return decoder.decodedGlb();
}

SingleBufferGlb singleBufferGlb(std::span<const std::byte> bytes, const std::string& displayName,
                                const std::filesystem::path& baseDir,
                                const BufferFileReader& readFile) {
  Decoder decoder(bytes, displayName, baseDir, readFile);
  SingleBufferGlb out;
  out.glb = decoder.decodedGlb();
  out.sourceBytes = decoder.sourceBytes();
  return out;
}

}  // namespace aof
