// A loop body unrolled U times and interleaved op by op, as spu-gcc schedules an unrolled
// loop: every value holds U quadwords (one per copy of the body) and every operation issues
// its U instructions back to back, so the in-order schedule of the CountingMachine sees the
// copies' independent instructions side by side and hides latencies the way the chip does.
// Splats and constants are made once and shared by the copies (hoisted out of the loop).
//
//   Unrolled<CountingMachine, 2> m(counting);
//   auto x = m.madd(a, b, c);  // two fma, one per copy
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "spu_sim/simd.h"

namespace aof::spu {

template <SpuMachine M, int U>
class Unrolled {
  static_assert(U >= 1);

 public:
  static constexpr int kCopies = U;
  using Base = M;
  using f4 = std::array<typename M::f4, U>;
  using u4 = std::array<typename M::u4, U>;
  using i4 = std::array<typename M::i4, U>;

  explicit Unrolled(M& base) : m_(base) {}

  M& base() { return m_; }

  // One value for every copy, at no cost (a register the copies share).
  template <class V>
  static std::array<V, U> share(const V& v) {
    std::array<V, U> out;
    out.fill(v);
    return out;
  }

  // ---- values: made once, shared ---------------------------------------------------------
  f4 splats(float x) { return share(m_.splats(x)); }
  u4 splats(std::uint32_t x) { return share(m_.splats(x)); }
  i4 splats(std::int32_t x) { return share(m_.splats(x)); }
  f4 constF4(float a, float b, float c, float d) { return share(m_.constF4(a, b, c, d)); }
  u4 constU4(const std::array<std::uint32_t, 4>& w) { return share(m_.constU4(w)); }
  i4 constI4(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) {
    return share(m_.constI4(a, b, c, d));
  }

  template <class V>
  u4 asU4(const std::array<V, U>& a) {
    return each([this](const V& x) { return m_.asU4(x); }, a);
  }
  template <class V>
  i4 asI4(const std::array<V, U>& a) {
    return each([this](const V& x) { return m_.asI4(x); }, a);
  }
  template <class V>
  f4 asF4(const std::array<V, U>& a) {
    return each([this](const V& x) { return m_.asF4(x); }, a);
  }

  // ---- element-wise operations -------------------------------------------------------------
  template <class V>
  std::array<V, U> add(const std::array<V, U>& a, const std::array<V, U>& b) {
    return each([this](const V& x, const V& y) { return m_.add(x, y); }, a, b);
  }
  template <class V>
  std::array<V, U> sub(const std::array<V, U>& a, const std::array<V, U>& b) {
    return each([this](const V& x, const V& y) { return m_.sub(x, y); }, a, b);
  }
  f4 mul(const f4& a, const f4& b) {
    return each([this](const auto& x, const auto& y) { return m_.mul(x, y); }, a, b);
  }
  f4 madd(const f4& a, const f4& b, const f4& c) {
    return each([this](const auto& x, const auto& y, const auto& z) { return m_.madd(x, y, z); }, a,
                b, c);
  }
  f4 msub(const f4& a, const f4& b, const f4& c) {
    return each([this](const auto& x, const auto& y, const auto& z) { return m_.msub(x, y, z); }, a,
                b, c);
  }
  f4 nmsub(const f4& a, const f4& b, const f4& c) {
    return each([this](const auto& x, const auto& y, const auto& z) { return m_.nmsub(x, y, z); },
                a, b, c);
  }
  // Every copy's estimate, then every copy's interpolation (fi waits on its estimate).
  f4 re(const f4& a) {
    std::array<typename M::Estimate, U> e;
    for (int u = 0; u < U; ++u) e[u] = m_.reEstimate(a[u]);
    return each([this](const auto& x) { return m_.interpolate(x); }, e);
  }
  f4 rsqrte(const f4& a) {
    std::array<typename M::Estimate, U> e;
    for (int u = 0; u < U; ++u) e[u] = m_.rsqrteEstimate(a[u]);
    return each([this](const auto& x) { return m_.interpolate(x); }, e);
  }

  template <class V>
  u4 cmpgt(const std::array<V, U>& a, const std::array<V, U>& b) {
    return each([this](const V& x, const V& y) { return m_.cmpgt(x, y); }, a, b);
  }
  template <class V>
  u4 cmpeq(const std::array<V, U>& a, const std::array<V, U>& b) {
    return each([this](const V& x, const V& y) { return m_.cmpeq(x, y); }, a, b);
  }

  template <class V>
  std::array<V, U> sel(const std::array<V, U>& a, const std::array<V, U>& b, const u4& mask) {
    return each([this](const V& x, const V& y, const auto& k) { return m_.sel(x, y, k); }, a, b,
                mask);
  }
  template <class V>
  std::array<V, U> bitAnd(const std::array<V, U>& a, const std::array<V, U>& b) {
    return each([this](const V& x, const V& y) { return m_.bitAnd(x, y); }, a, b);
  }
  template <class V>
  std::array<V, U> bitOr(const std::array<V, U>& a, const std::array<V, U>& b) {
    return each([this](const V& x, const V& y) { return m_.bitOr(x, y); }, a, b);
  }
  template <class V>
  std::array<V, U> bitXor(const std::array<V, U>& a, const std::array<V, U>& b) {
    return each([this](const V& x, const V& y) { return m_.bitXor(x, y); }, a, b);
  }
  template <class V>
  std::array<V, U> andc(const std::array<V, U>& a, const std::array<V, U>& b) {
    return each([this](const V& x, const V& y) { return m_.andc(x, y); }, a, b);
  }
  template <class V>
  std::array<V, U> nor(const std::array<V, U>& a, const std::array<V, U>& b) {
    return each([this](const V& x, const V& y) { return m_.nor(x, y); }, a, b);
  }
  template <class V>
  std::array<V, U> min(const std::array<V, U>& a, const std::array<V, U>& b) {
    return each([this](const V& x, const V& y) { return m_.min(x, y); }, a, b);
  }
  template <class V>
  std::array<V, U> max(const std::array<V, U>& a, const std::array<V, U>& b) {
    return each([this](const V& x, const V& y) { return m_.max(x, y); }, a, b);
  }

  template <class V>
  f4 convtf(const std::array<V, U>& a) {
    return each([this](const V& x) { return m_.convtf(x); }, a);
  }
  i4 convts(const f4& a) {
    return each([this](const auto& x) { return m_.convts(x); }, a);
  }
  u4 convtu(const f4& a) {
    return each([this](const auto& x) { return m_.convtu(x); }, a);
  }

  template <class V>
  std::array<V, U> sl(const std::array<V, U>& a, unsigned count) {
    return each([this, count](const V& x) { return m_.sl(x, count); }, a);
  }
  template <class V>
  std::array<V, U> sr(const std::array<V, U>& a, unsigned count) {
    return each([this, count](const V& x) { return m_.sr(x, count); }, a);
  }
  template <class V>
  std::array<V, U> shuffle(const std::array<V, U>& a, const std::array<V, U>& b,
                           const u4& pattern) {
    return each([this](const V& x, const V& y, const auto& p) { return m_.shuffle(x, y, p); }, a, b,
                pattern);
  }

  // The copies' loads first, then their shuffles, then their selects (the instructions of
  // U gather4s, ordered so that none waits on the one just before it).
  u4 gather4(std::span<const std::byte> table, const u4& byteOffsets) {
    std::array<typename M::GatherLoads, U> loads;
    for (int u = 0; u < U; ++u) loads[u] = m_.gatherLoads(table, byteOffsets[u]);
    std::array<typename M::GatherPlaced, U> placed;
    for (int u = 0; u < U; ++u) placed[u] = m_.gatherPlace(loads[u]);
    u4 out;
    for (int u = 0; u < U; ++u) out[u] = m_.gatherMerge(placed[u]);
    return out;
  }

  // Two independent instructions per copy, alternating copy by copy: even(u) then odd(u)
  // issue one instruction each for copy u (on the base machine). An even-pipe instruction
  // followed by an odd-pipe one can dual-issue; ops issued copy block by copy block rarely do.
  template <class Even, class Odd>
  void interleave(Even&& even, Odd&& odd) {
    for (int u = 0; u < U; ++u) {
      even(u);
      odd(u);
    }
  }

  // ---- local store: copy u's quadword lies copyStride bytes after copy u-1's ---------------
  f4 loadF4(std::span<const std::byte> ls, std::size_t byteOffset, std::size_t copyStride) {
    f4 out;
    for (int u = 0; u < U; ++u) out[u] = m_.loadF4(ls, byteOffset + u * copyStride);
    return out;
  }
  u4 loadU4(std::span<const std::byte> ls, std::size_t byteOffset, std::size_t copyStride) {
    u4 out;
    for (int u = 0; u < U; ++u) out[u] = m_.loadU4(ls, byteOffset + u * copyStride);
    return out;
  }
  template <class V>
  void store(std::span<std::byte> ls, std::size_t byteOffset, std::size_t copyStride,
             const std::array<V, U>& a) {
    for (int u = 0; u < U; ++u) m_.store(ls, byteOffset + u * copyStride, a[u]);
  }

  // ---- control code: once per unrolled iteration ------------------------------------------
  void branch(bool hinted, bool taken = true) { m_.branch(hinted, taken); }
  void scalarOp(Pipe pipe, std::uint32_t latency) { m_.scalarOp(pipe, latency); }
  void drainPipeline() { m_.drainPipeline(); }
  InstructionCounts counts() const { return m_.counts(); }

 private:
  template <class F, class... A>
  static auto each(F&& f, const A&... a) {
    using R = decltype(f(a[0]...));
    std::array<R, U> out;
    for (int u = 0; u < U; ++u) out[u] = f(a[u]...);
    return out;
  }

  M& m_;
};

}  // namespace aof::spu
