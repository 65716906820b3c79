#include <unistd.h>

#include "base/field.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "base/error.h"

namespace aof {
namespace {

FieldVolume sampleField() {
  FieldVolume f;
  f.res = {5, 3, 2};
  f.box = {{-1, -2, -3}, {1, 2, 3}};
  f.cube = 16;
  f.boundary = Boundary::Max;
  f.method = "naive";
  f.voxels.resize(f.voxelCount());
  for (size_t i = 0; i < f.voxels.size(); ++i)
    f.voxels[i] = glm::vec4(glm::normalize(glm::vec3(1.0f + i, -2.0f, 0.5f * i)),
                            static_cast<float>(i) / f.voxels.size());
  return f;
}

TEST(Field, ExrRoundTripIsLossless) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("aof_field_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const FieldVolume f = sampleField();
  writeFieldExr(f, dir / "f.aofield.exr");
  const FieldVolume g = readFieldExr(dir / "f.aofield.exr");
  EXPECT_EQ(g.res, f.res);
  EXPECT_EQ(g.box.min, f.box.min);
  EXPECT_EQ(g.box.max, f.box.max);
  EXPECT_EQ(g.boundary, Boundary::Max);
  ASSERT_EQ(g.voxels.size(), f.voxels.size());
  for (size_t i = 0; i < f.voxels.size(); ++i) EXPECT_EQ(g.voxels[i], f.voxels[i]);
}

TEST(Field, RuntimeLayoutAndQuantisation) {
  const FieldVolume f = sampleField();
  const RuntimeField r = toRuntime(f);
  EXPECT_EQ(r.header.rowPitch, 32u);  // 5 voxels * 4 bytes = 20, padded to 32
  EXPECT_EQ(r.header.slicePitch, 96u);
  const std::vector<std::byte> bytes = encodeRuntimeField(r);
  EXPECT_EQ(bytes.size(), 128u + 96u * 2);
  const RuntimeField d = decodeRuntimeField(bytes, "mem");
  EXPECT_EQ(d.texels, r.texels);
  const glm::vec4& v = f.voxels[f.index(3, 2, 1)];
  const uint8_t* t = d.texel(3, 2, 1);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(t[c] / 255.0 * 2 - 1, v[c], 1.0 / 255);
  EXPECT_NEAR(t[3] / 255.0, v.w, 0.5 / 255 + 1e-6);
}

TEST(Field, RuntimeDecoderRejectsDamage) {
  std::vector<std::byte> bytes = encodeRuntimeField(toRuntime(sampleField()));
  EXPECT_THROW(decodeRuntimeField(std::span(bytes).first(100), "short"), Error);
  std::vector<std::byte> truncated(bytes.begin(), bytes.end() - 1);
  EXPECT_THROW(decodeRuntimeField(truncated, "truncated"), Error);
  bytes[16] = std::byte{0};  // res.x = 0
  EXPECT_THROW(decodeRuntimeField(bytes, "bad res"), Error);
}

}  // namespace
}  // namespace aof
