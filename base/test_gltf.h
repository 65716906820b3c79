// Test support: glTF files built in memory (a GLB from its JSON and binary chunk) and loaded
// with Scene::loadFromMemory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/scene.h"

namespace aof::test_gltf {

using nlohmann::json;

inline std::vector<unsigned char> glb(const json& doc, const std::vector<unsigned char>& bin) {
  std::string text = doc.dump();
  while (text.size() % 4) text.push_back(' ');
  std::vector<unsigned char> padded = bin;
  while (padded.size() % 4) padded.push_back(0);
  std::vector<unsigned char> out;
  auto u32 = [&](uint32_t v) {
    for (int k = 0; k < 4; ++k) out.push_back(static_cast<unsigned char>(v >> (8 * k)));
  };
  u32(0x46546C67u);
  u32(2);
  u32(static_cast<uint32_t>(28 + text.size() + padded.size()));
  u32(static_cast<uint32_t>(text.size()));
  u32(0x4E4F534Au);
  out.insert(out.end(), text.begin(), text.end());
  u32(static_cast<uint32_t>(padded.size()));
  u32(0x004E4942u);
  out.insert(out.end(), padded.begin(), padded.end());
  return out;
}

inline Scene load(const std::vector<unsigned char>& bytes, const std::filesystem::path& dir = {}) {
  return Scene::loadFromMemory(std::as_bytes(std::span(bytes.data(), bytes.size())), "test.glb",
                               dir);
}

inline std::vector<unsigned char> bytesOf(const void* p, size_t n) {
  const auto* b = static_cast<const unsigned char*>(p);
  return {b, b + n};
}

inline void align4(std::vector<unsigned char>& v) {
  while (v.size() % 4) v.push_back(0);
}

// Appends `n` bytes at `p` to `bin` (4-aligned) and a bufferView of buffer 0 over them to
// `views`.
inline void appendView(std::vector<unsigned char>& bin, json& views, const void* p, size_t n) {
  align4(bin);
  views.push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", n}});
  const std::vector<unsigned char> b = bytesOf(p, n);
  bin.insert(bin.end(), b.begin(), b.end());
}

// Loading `bytes` (a GLB or a .gltf's text) fails with an aof::Error whose message holds
// `needle`.
inline void expectRefused(const std::vector<unsigned char>& bytes, const std::string& needle) {
  try {
    load(bytes);
    ADD_FAILURE() << "loaded, expected an error naming '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

inline void expectRefused(std::string_view gltfText, const std::string& needle) {
  expectRefused(std::vector<unsigned char>(gltfText.begin(), gltfText.end()), needle);
}

}  // namespace aof::test_gltf
