// NativeMachine: the SPU-shaped 4-wide SIMD layer, executed directly with SSE4.1.
#pragma once

#include <smmintrin.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>

#include "spu_sim/simd_timing.h"

namespace aof::spu {

// A quadword load/store or gather at a misaligned or out-of-range local-store offset.
class QuadwordAccessError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace simd_detail {
[[noreturn]] void throwQuadwordAccess(const char* what, std::size_t byteOffset,
                                      std::size_t spanBytes, std::size_t addressLow4);
[[noreturn]] void throwLane(int lane);

inline void checkQuadword(const char* what, const std::byte* base, std::size_t spanBytes,
                          std::size_t byteOffset) {
  const std::size_t low4 = (reinterpret_cast<std::uintptr_t>(base) + byteOffset) & 15u;
  if (low4 != 0 || byteOffset > spanBytes || spanBytes - byteOffset < 16) [[unlikely]] {
    throwQuadwordAccess(what, byteOffset, spanBytes, low4);
  }
}
inline void checkLane(int lane) {
  if (lane < 0 || lane > 3) [[unlikely]]
    throwLane(lane);
}
}  // namespace simd_detail

// Byte pattern for shuffle() that moves whole words: word j of the result is word w_j of
// the concatenation a||b (0..3 from a, 4..7 from b).
constexpr std::array<std::uint32_t, 4> wordShufflePattern(int w0, int w1, int w2, int w3) {
  const int words[4] = {w0, w1, w2, w3};
  std::array<std::uint32_t, 4> pattern{};
  for (int j = 0; j < 4; ++j) {
    for (int k = 0; k < 4; ++k) pattern[j] |= std::uint32_t(4 * words[j] + k) << (8 * k);
  }
  return pattern;
}

// Runs the SPU-shaped operations on the host at full speed, with no bookkeeping; counts()
// is always zero. Lane j of a value is element j in memory order (word j of a quadword).
class NativeMachine {
 public:
  struct f4 {
    __m128 v;
  };
  struct u4 {
    __m128i v;
  };
  struct i4 {
    __m128i v;
  };

  // ---- values -------------------------------------------------------------------------
  f4 splats(float x) const { return {_mm_set1_ps(x)}; }
  u4 splats(std::uint32_t x) const { return {_mm_set1_epi32(static_cast<int>(x))}; }
  i4 splats(std::int32_t x) const { return {_mm_set1_epi32(x)}; }
  f4 constF4(float a, float b, float c, float d) const { return {_mm_setr_ps(a, b, c, d)}; }
  u4 constU4(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) const {
    return {_mm_setr_epi32(int(a), int(b), int(c), int(d))};
  }
  u4 constU4(const std::array<std::uint32_t, 4>& w) const {
    return constU4(w[0], w[1], w[2], w[3]);
  }
  i4 constI4(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) const {
    return {_mm_setr_epi32(a, b, c, d)};
  }

  // Reinterpretations: registers are untyped on the SPU, so these cost nothing.
  u4 asU4(f4 a) const { return {_mm_castps_si128(a.v)}; }
  u4 asU4(i4 a) const { return {a.v}; }
  i4 asI4(f4 a) const { return {_mm_castps_si128(a.v)}; }
  i4 asI4(u4 a) const { return {a.v}; }
  f4 asF4(u4 a) const { return {_mm_castsi128_ps(a.v)}; }
  f4 asF4(i4 a) const { return {_mm_castsi128_ps(a.v)}; }

  // ---- float arithmetic (the "fused" forms round twice here; see docs/timing-model.md) --
  f4 add(f4 a, f4 b) const { return {_mm_add_ps(a.v, b.v)}; }
  f4 sub(f4 a, f4 b) const { return {_mm_sub_ps(a.v, b.v)}; }
  f4 mul(f4 a, f4 b) const { return {_mm_mul_ps(a.v, b.v)}; }
  f4 madd(f4 a, f4 b, f4 c) const { return {_mm_add_ps(_mm_mul_ps(a.v, b.v), c.v)}; }   // a*b + c
  f4 msub(f4 a, f4 b, f4 c) const { return {_mm_sub_ps(_mm_mul_ps(a.v, b.v), c.v)}; }   // a*b - c
  f4 nmsub(f4 a, f4 b, f4 c) const { return {_mm_sub_ps(c.v, _mm_mul_ps(a.v, b.v))}; }  // c - a*b
  f4 re(f4 a) const { return {_mm_rcp_ps(a.v)}; }        // ~12-bit 1/a (frest + fi)
  f4 rsqrte(f4 a) const { return {_mm_rsqrt_ps(a.v)}; }  // ~12-bit 1/sqrt(a) (frsqest + fi)

  // ---- integer arithmetic --------------------------------------------------------------
  u4 add(u4 a, u4 b) const { return {_mm_add_epi32(a.v, b.v)}; }
  i4 add(i4 a, i4 b) const { return {_mm_add_epi32(a.v, b.v)}; }
  u4 sub(u4 a, u4 b) const { return {_mm_sub_epi32(a.v, b.v)}; }
  i4 sub(i4 a, i4 b) const { return {_mm_sub_epi32(a.v, b.v)}; }

  // ---- compares: all-ones lanes where true ----------------------------------------------
  u4 cmpgt(f4 a, f4 b) const { return {_mm_castps_si128(_mm_cmpgt_ps(a.v, b.v))}; }
  u4 cmpgt(i4 a, i4 b) const { return {_mm_cmpgt_epi32(a.v, b.v)}; }
  u4 cmpgt(u4 a, u4 b) const {
    const __m128i bias = _mm_set1_epi32(INT32_MIN);
    return {_mm_cmpgt_epi32(_mm_xor_si128(a.v, bias), _mm_xor_si128(b.v, bias))};
  }
  u4 cmpeq(f4 a, f4 b) const { return {_mm_castps_si128(_mm_cmpeq_ps(a.v, b.v))}; }
  u4 cmpeq(i4 a, i4 b) const { return {_mm_cmpeq_epi32(a.v, b.v)}; }
  u4 cmpeq(u4 a, u4 b) const { return {_mm_cmpeq_epi32(a.v, b.v)}; }
  u4 cmpabsgt(f4 a, f4 b) const {  // |a| > |b|
    const __m128 magnitude = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    return {_mm_castps_si128(_mm_cmpgt_ps(_mm_and_ps(a.v, magnitude), _mm_and_ps(b.v, magnitude)))};
  }

  // ---- select and logic: bitwise, like spu_sel / spu_and ... ----------------------------
  u4 sel(u4 a, u4 b, u4 mask) const {
    return {bitSelect(a.v, b.v, mask.v)};
  }  // b where mask bits set
  i4 sel(i4 a, i4 b, u4 mask) const { return {bitSelect(a.v, b.v, mask.v)}; }
  f4 sel(f4 a, f4 b, u4 mask) const {
    return {_mm_castsi128_ps(bitSelect(_mm_castps_si128(a.v), _mm_castps_si128(b.v), mask.v))};
  }
  u4 bitAnd(u4 a, u4 b) const { return {_mm_and_si128(a.v, b.v)}; }
  u4 bitOr(u4 a, u4 b) const { return {_mm_or_si128(a.v, b.v)}; }
  u4 bitXor(u4 a, u4 b) const { return {_mm_xor_si128(a.v, b.v)}; }
  u4 andc(u4 a, u4 b) const { return {_mm_andnot_si128(b.v, a.v)}; }  // a & ~b
  u4 nor(u4 a, u4 b) const { return {_mm_xor_si128(_mm_or_si128(a.v, b.v), _mm_set1_epi32(-1))}; }
  i4 bitAnd(i4 a, i4 b) const { return {_mm_and_si128(a.v, b.v)}; }
  i4 bitOr(i4 a, i4 b) const { return {_mm_or_si128(a.v, b.v)}; }
  i4 bitXor(i4 a, i4 b) const { return {_mm_xor_si128(a.v, b.v)}; }
  i4 andc(i4 a, i4 b) const { return {_mm_andnot_si128(b.v, a.v)}; }
  i4 nor(i4 a, i4 b) const { return {_mm_xor_si128(_mm_or_si128(a.v, b.v), _mm_set1_epi32(-1))}; }
  f4 bitAnd(f4 a, f4 b) const { return {_mm_and_ps(a.v, b.v)}; }
  f4 bitOr(f4 a, f4 b) const { return {_mm_or_ps(a.v, b.v)}; }
  f4 bitXor(f4 a, f4 b) const { return {_mm_xor_ps(a.v, b.v)}; }
  f4 andc(f4 a, f4 b) const { return {_mm_andnot_ps(b.v, a.v)}; }
  f4 nor(f4 a, f4 b) const { return asF4(nor(asU4(a), asU4(b))); }

  // ---- conversions (scale 0); float -> int truncates toward zero and saturates, NaN -> 0 --
  f4 convtf(i4 a) const { return {_mm_cvtepi32_ps(a.v)}; }
  f4 convtf(u4 a) const {
    const __m128 high = _mm_cvtepi32_ps(_mm_srli_epi32(a.v, 16));
    const __m128 low = _mm_cvtepi32_ps(_mm_and_si128(a.v, _mm_set1_epi32(0xffff)));
    return {_mm_add_ps(_mm_mul_ps(high, _mm_set1_ps(65536.0f)), low)};
  }
  i4 convts(f4 a) const {
    const __m128i truncated = _mm_cvttps_epi32(a.v);
    const __m128i tooBig = _mm_castps_si128(_mm_cmpge_ps(a.v, _mm_set1_ps(2147483648.0f)));
    const __m128i saturated = bitSelect(truncated, _mm_set1_epi32(INT32_MAX), tooBig);
    return {_mm_andnot_si128(_mm_castps_si128(_mm_cmpunord_ps(a.v, a.v)), saturated)};
  }
  u4 convtu(f4 a) const {
    const __m128 two31 = _mm_set1_ps(2147483648.0f);
    const __m128i low = _mm_cvttps_epi32(a.v);
    const __m128i high =
        _mm_xor_si128(_mm_cvttps_epi32(_mm_sub_ps(a.v, two31)), _mm_set1_epi32(INT32_MIN));
    __m128i r = bitSelect(low, high, _mm_castps_si128(_mm_cmpge_ps(a.v, two31)));
    r = _mm_or_si128(r, _mm_castps_si128(_mm_cmpge_ps(a.v, _mm_set1_ps(4294967296.0f))));
    return {_mm_and_si128(r, _mm_castps_si128(_mm_cmpgt_ps(a.v, _mm_setzero_ps())))};
  }

  // ---- shifts by a count (counts above 31 give 0, or the sign for sr(i4)) ----------------
  u4 sl(u4 a, unsigned count) const { return {_mm_sll_epi32(a.v, _mm_cvtsi32_si128(int(count)))}; }
  i4 sl(i4 a, unsigned count) const { return {_mm_sll_epi32(a.v, _mm_cvtsi32_si128(int(count)))}; }
  u4 sr(u4 a, unsigned count) const {
    return {_mm_srl_epi32(a.v, _mm_cvtsi32_si128(int(count)))};
  }  // rotmi
  i4 sr(i4 a, unsigned count) const {
    return {_mm_sra_epi32(a.v, _mm_cvtsi32_si128(int(count)))};
  }                                    // rotmai
  u4 rl(u4 a, unsigned count) const {  // rotate left, count mod 32
    count &= 31u;
    return {_mm_or_si128(_mm_sll_epi32(a.v, _mm_cvtsi32_si128(int(count))),
                         _mm_srl_epi32(a.v, _mm_cvtsi32_si128(int(32 - count))))};
  }

  // ---- shuffles --------------------------------------------------------------------------
  // spu_shuffle: result byte i is byte p of a||b for a pattern byte p in 0x00..0x1f, 0x00
  // for 0x80..0xbf, 0xff for 0xc0..0xdf, 0x80 for 0xe0..0xff. Byte numbering is the host's:
  // byte k of lane j is byte 4j+k, least significant first (see wordShufflePattern).
  u4 shuffle(u4 a, u4 b, u4 pattern) const { return {shuffleBytes(a.v, b.v, pattern.v)}; }
  i4 shuffle(i4 a, i4 b, u4 pattern) const { return {shuffleBytes(a.v, b.v, pattern.v)}; }
  f4 shuffle(f4 a, f4 b, u4 pattern) const {
    return {
        _mm_castsi128_ps(shuffleBytes(_mm_castps_si128(a.v), _mm_castps_si128(b.v), pattern.v))};
  }
  u4 splatLane(u4 a, int lane) const { return {broadcastLane(a.v, lane)}; }
  i4 splatLane(i4 a, int lane) const { return {broadcastLane(a.v, lane)}; }
  f4 splatLane(f4 a, int lane) const { return asF4(splatLane(asU4(a), lane)); }
  // Rows become columns (8 shuffles on the SPU).
  std::array<f4, 4> transpose(const std::array<f4, 4>& rows) const {
    __m128 r0 = rows[0].v, r1 = rows[1].v, r2 = rows[2].v, r3 = rows[3].v;
    _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
    return {f4{r0}, f4{r1}, f4{r2}, f4{r3}};
  }
  std::array<u4, 4> transpose(const std::array<u4, 4>& rows) const {
    const std::array<f4, 4> t =
        transpose(std::array<f4, 4>{asF4(rows[0]), asF4(rows[1]), asF4(rows[2]), asF4(rows[3])});
    return {asU4(t[0]), asU4(t[1]), asU4(t[2]), asU4(t[3])};
  }

  // ---- min/max as compare + select, two instructions as on the SPU -----------------------
  f4 min(f4 a, f4 b) const { return sel(a, b, cmpgt(a, b)); }
  f4 max(f4 a, f4 b) const { return sel(b, a, cmpgt(a, b)); }
  i4 min(i4 a, i4 b) const { return sel(a, b, cmpgt(a, b)); }
  i4 max(i4 a, i4 b) const { return sel(b, a, cmpgt(a, b)); }
  u4 min(u4 a, u4 b) const { return sel(a, b, cmpgt(a, b)); }
  u4 max(u4 a, u4 b) const { return sel(b, a, cmpgt(a, b)); }

  // ---- lanes -----------------------------------------------------------------------------
  float extract(f4 a, int lane) const { return lanes(a)[checkedLane(lane)]; }
  std::uint32_t extract(u4 a, int lane) const { return lanes(a)[checkedLane(lane)]; }
  std::int32_t extract(i4 a, int lane) const { return lanes(a)[checkedLane(lane)]; }
  f4 insert(float x, f4 a, int lane) const {
    std::array<float, 4> l = lanes(a);
    l[checkedLane(lane)] = x;
    return {_mm_loadu_ps(l.data())};
  }
  u4 insert(std::uint32_t x, u4 a, int lane) const {
    std::array<std::uint32_t, 4> l = lanes(a);
    l[checkedLane(lane)] = x;
    return {_mm_loadu_si128(reinterpret_cast<const __m128i*>(l.data()))};
  }
  i4 insert(std::int32_t x, i4 a, int lane) const {
    return asI4(insert(std::uint32_t(x), asU4(a), lane));
  }

  // ---- local store: 16-byte-aligned quadwords only ---------------------------------------
  f4 loadF4(std::span<const std::byte> ls, std::size_t byteOffset) const {
    simd_detail::checkQuadword("load", ls.data(), ls.size(), byteOffset);
    return {_mm_load_ps(reinterpret_cast<const float*>(ls.data() + byteOffset))};
  }
  u4 loadU4(std::span<const std::byte> ls, std::size_t byteOffset) const {
    simd_detail::checkQuadword("load", ls.data(), ls.size(), byteOffset);
    return {_mm_load_si128(reinterpret_cast<const __m128i*>(ls.data() + byteOffset))};
  }
  i4 loadI4(std::span<const std::byte> ls, std::size_t byteOffset) const {
    return asI4(loadU4(ls, byteOffset));
  }
  void store(std::span<std::byte> ls, std::size_t byteOffset, f4 a) const {
    simd_detail::checkQuadword("store", ls.data(), ls.size(), byteOffset);
    _mm_store_ps(reinterpret_cast<float*>(ls.data() + byteOffset), a.v);
  }
  void store(std::span<std::byte> ls, std::size_t byteOffset, u4 a) const {
    simd_detail::checkQuadword("store", ls.data(), ls.size(), byteOffset);
    _mm_store_si128(reinterpret_cast<__m128i*>(ls.data() + byteOffset), a.v);
  }
  void store(std::span<std::byte> ls, std::size_t byteOffset, i4 a) const {
    store(ls, byteOffset, asU4(a));
  }
  template <class T, std::size_t E>
  f4 loadF4(std::span<T, E> ls, std::size_t byteOffset) const {
    return loadF4(std::span<const std::byte>(std::as_bytes(ls)), byteOffset);
  }
  template <class T, std::size_t E>
  u4 loadU4(std::span<T, E> ls, std::size_t byteOffset) const {
    return loadU4(std::span<const std::byte>(std::as_bytes(ls)), byteOffset);
  }
  template <class T, std::size_t E>
  i4 loadI4(std::span<T, E> ls, std::size_t byteOffset) const {
    return loadI4(std::span<const std::byte>(std::as_bytes(ls)), byteOffset);
  }
  template <class T, std::size_t E, class V>
  void store(std::span<T, E> ls, std::size_t byteOffset, V a) const {
    store(std::span<std::byte>(std::as_writable_bytes(ls)), byteOffset, a);
  }

  // Four 32-bit words at 4-byte-aligned byte offsets into `table` (4 lqx + 4 shufb + 3 selb
  // on the SPU).
  u4 gather4(std::span<const std::byte> table, u4 byteOffsets) const {
    const std::array<std::uint32_t, 4> offsets = lanes(byteOffsets);
    std::array<std::uint32_t, 4> words;
    for (int j = 0; j < 4; ++j) {
      checkGatherOffset(table, offsets[j]);
      std::memcpy(&words[j], table.data() + offsets[j], 4);
    }
    return constU4(words);
  }
  template <class T, std::size_t E>
  u4 gather4(std::span<T, E> table, u4 byteOffsets) const {
    return gather4(std::span<const std::byte>(std::as_bytes(table)), byteOffsets);
  }
  // re and rsqrte in the CountingMachine's two steps; natively the first does it all.
  using Estimate = f4;
  f4 reEstimate(f4 a) const { return re(a); }
  f4 rsqrteEstimate(f4 a) const { return rsqrte(a); }
  f4 interpolate(f4 e) const { return e; }
  // gather4 in the CountingMachine's three steps; natively the first does it all.
  using GatherLoads = u4;
  using GatherPlaced = u4;
  u4 gatherLoads(std::span<const std::byte> table, u4 byteOffsets) const {
    return gather4(table, byteOffsets);
  }
  u4 gatherPlace(u4 loads) const { return loads; }
  u4 gatherMerge(u4 placed) const { return placed; }

  // ---- control code and counts: no cost on the native path -------------------------------
  void branch(bool /*hinted*/, bool /*taken*/ = true) const {}
  void scalarOp(Pipe, std::uint32_t /*latency*/) const {}
  void drainPipeline() const {}
  InstructionCounts counts() const { return {}; }
  void reset() const {}

  // ---- host-side inspection (no SPU instruction) -----------------------------------------
  static std::array<float, 4> lanes(f4 a) {
    std::array<float, 4> l;
    _mm_storeu_ps(l.data(), a.v);
    return l;
  }
  static std::array<std::uint32_t, 4> lanes(u4 a) {
    std::array<std::uint32_t, 4> l;
    _mm_storeu_si128(reinterpret_cast<__m128i*>(l.data()), a.v);
    return l;
  }
  static std::array<std::int32_t, 4> lanes(i4 a) {
    std::array<std::int32_t, 4> l;
    _mm_storeu_si128(reinterpret_cast<__m128i*>(l.data()), a.v);
    return l;
  }

 private:
  static __m128i bitSelect(__m128i a, __m128i b, __m128i mask) {
    return _mm_or_si128(_mm_and_si128(mask, b), _mm_andnot_si128(mask, a));
  }
  static __m128i shuffleBytes(__m128i a, __m128i b, __m128i pattern) {
    const __m128i index = _mm_and_si128(pattern, _mm_set1_epi8(0x0f));
    const __m128i fromB =
        _mm_cmpeq_epi8(_mm_and_si128(pattern, _mm_set1_epi8(0x10)), _mm_set1_epi8(0x10));
    const __m128i picked =
        _mm_blendv_epi8(_mm_shuffle_epi8(a, index), _mm_shuffle_epi8(b, index), fromB);
    const __m128i bit6 =
        _mm_cmpeq_epi8(_mm_and_si128(pattern, _mm_set1_epi8(0x40)), _mm_set1_epi8(0x40));
    const __m128i bit5 =
        _mm_cmpeq_epi8(_mm_and_si128(pattern, _mm_set1_epi8(0x20)), _mm_set1_epi8(0x20));
    const __m128i special =
        _mm_and_si128(bit6, _mm_blendv_epi8(_mm_set1_epi8(-1), _mm_set1_epi8(char(0x80)), bit5));
    return _mm_blendv_epi8(picked, special, pattern);  // pattern's top bit selects the constants
  }
  static __m128i broadcastLane(__m128i a, int lane) {
    switch (checkedLane(lane)) {
      case 0:
        return _mm_shuffle_epi32(a, 0x00);
      case 1:
        return _mm_shuffle_epi32(a, 0x55);
      case 2:
        return _mm_shuffle_epi32(a, 0xaa);
      default:
        return _mm_shuffle_epi32(a, 0xff);
    }
  }
  static int checkedLane(int lane) {
    simd_detail::checkLane(lane);
    return lane;
  }
  static void checkGatherOffset(std::span<const std::byte> table, std::uint32_t offset) {
    const std::size_t low2 = (reinterpret_cast<std::uintptr_t>(table.data()) + offset) & 3u;
    if (low2 != 0 || offset > table.size() || table.size() - offset < 4) [[unlikely]] {
      simd_detail::throwQuadwordAccess("gather4 word", offset, table.size(), low2);
    }
  }
};

}  // namespace aof::spu
