// DXT5 (BC3) block decoding as the SPU decal jobs do it, with libsquish's exact semantics
// (squish::Decompress with kDxt5, which the reference engine's texels come from,
// base/decal.cpp decodeDecalTexels): the test dxt5_decode_test.cpp checks every bit.
//
// A block is 16 bytes: alpha endpoints a0, a1 and 16 3-bit indices (bytes 0..7), then the
// colour endpoints c0, c1 as 5:6:5 words and 16 2-bit indices (bytes 8..15), all little
// endian, texels row by row.
#pragma once

#include <array>
#include <cstdint>

#include "spu_sim/simd.h"

namespace aof::spu {

inline constexpr std::uint32_t kDxt5BlockBytes = 16;
inline constexpr std::uint32_t kDxt5TexelBytes = 4;  // decoded RGBA8

// Decodes one block into 16 RGBA8 texels: texel (x, y) of the block at
// out + y * rowPitch + 4 * x.
inline void decodeDxt5Block(const std::uint8_t* block, std::uint8_t* out, std::uint32_t rowPitch) {
  // Alpha: 8 levels when a0 > a1, else 6 levels plus 0 and 255; integer division, as squish.
  const int a0 = block[0], a1 = block[1];
  std::array<std::uint8_t, 8> alpha{static_cast<std::uint8_t>(a0), static_cast<std::uint8_t>(a1)};
  if (a0 <= a1) {
    for (int i = 1; i < 5; ++i)
      alpha[1 + i] = static_cast<std::uint8_t>(((5 - i) * a0 + i * a1) / 5);
    alpha[6] = 0;
    alpha[7] = 255;
  } else {
    for (int i = 1; i < 7; ++i)
      alpha[1 + i] = static_cast<std::uint8_t>(((7 - i) * a0 + i * a1) / 7);
  }
  std::array<std::uint8_t, 16> alphaIndex;
  for (int half = 0; half < 2; ++half) {
    const std::uint32_t bits =
        block[2 + 3 * half] | block[3 + 3 * half] << 8 | block[4 + 3 * half] << 16;
    for (int j = 0; j < 8; ++j) alphaIndex[8 * half + j] = (bits >> (3 * j)) & 7;
  }
  // Colour: endpoints expanded by bit replication; DXT5 always has four colours, the two
  // between at (2 c0 + c1) / 3 and (c0 + 2 c1) / 3 with integer division, as squish.
  std::array<std::array<std::uint8_t, 3>, 4> colour{};
  for (int e = 0; e < 2; ++e) {
    const std::uint32_t v = block[8 + 2 * e] | block[9 + 2 * e] << 8;
    const std::uint32_t r = (v >> 11) & 0x1f, g = (v >> 5) & 0x3f, b = v & 0x1f;
    colour[e] = {static_cast<std::uint8_t>(r << 3 | r >> 2),
                 static_cast<std::uint8_t>(g << 2 | g >> 4),
                 static_cast<std::uint8_t>(b << 3 | b >> 2)};
  }
  for (int c = 0; c < 3; ++c) {
    const int p = colour[0][c], q = colour[1][c];
    colour[2][c] = static_cast<std::uint8_t>((2 * p + q) / 3);
    colour[3][c] = static_cast<std::uint8_t>((p + 2 * q) / 3);
  }
  for (int i = 0; i < 16; ++i) {
    const std::uint32_t ci = (block[12 + i / 4] >> (2 * (i % 4))) & 3;
    std::uint8_t* t = out + (i / 4) * rowPitch + 4 * (i % 4);
    t[0] = colour[ci][0];
    t[1] = colour[ci][1];
    t[2] = colour[ci][2];
    t[3] = alpha[alphaIndex[i]];
  }
}

// The decode's cost per block on the SPU, charged to the job's compute (docs/timing-model.md,
// "DXT5 decode"). Not counted from the C++ above but from the SIMD program it stands for,
// counted by hand: endpoints splatted and expanded (12 even), the two palettes' six derived
// entries as multiply-high by 1/3, 1/5, 1/7 (24 even), the 48 alpha index bits and 32 colour
// index bits spread to bytes with shifts and masks (16 even, 16 odd rotates/shuffles), and
// the 16 texels assembled by shufb look-ups into the palettes (8 odd) and stored (4 odd,
// 4 quadwords). Dual issue pairs the odd with the even work.
inline constexpr std::uint32_t kDxt5DecodeEvenOps = 52;
inline constexpr std::uint32_t kDxt5DecodeOddOps = 28;

template <SpuMachine B>
void chargeDxt5Decode(B& b, std::uint32_t blocks) {
  for (std::uint32_t k = 0; k < blocks; ++k) {
    for (std::uint32_t i = 0; i < kDxt5DecodeEvenOps; ++i) b.scalarOp(Pipe::Even, 2);
    for (std::uint32_t i = 0; i < kDxt5DecodeOddOps; ++i) b.scalarOp(Pipe::Odd, 4);
    b.branch(true);
  }
}

}  // namespace aof::spu
