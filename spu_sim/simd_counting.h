// CountingMachine: the NativeMachine's values, plus an in-order dual-issue SPU schedule.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "spu_sim/simd_native.h"
#include "spu_sim/simd_timing.h"

namespace aof::spu {

// Computes exactly what NativeMachine computes and schedules every SPU instruction the
// operation stands for: in order, an instruction issues no earlier than the previous one
// (in the same cycle only as the odd half of an even/odd pair) and no earlier than its
// operands are ready; its result is ready at issue + latency. Each value carries the cycle
// at which it is ready. Cycles count from construction or the last reset().
class CountingMachine {
 public:
  template <class Native>
  struct Timed {
    Native value;
    std::uint64_t ready = 0;
  };
  using f4 = Timed<NativeMachine::f4>;
  using u4 = Timed<NativeMachine::u4>;
  using i4 = Timed<NativeMachine::i4>;

  explicit CountingMachine(SimdTimingTable timing = {}) : timing_(timing) {}

  // ---- values -------------------------------------------------------------------------
  // A splat is a shufb of the scalar's preferred slot; a constant vector is a load from
  // the constant pool.
  f4 splats(float x) { return op(InstructionClass::Shuffle, native_.splats(x)); }
  u4 splats(std::uint32_t x) { return op(InstructionClass::Shuffle, native_.splats(x)); }
  i4 splats(std::int32_t x) { return op(InstructionClass::Shuffle, native_.splats(x)); }
  f4 constF4(float a, float b, float c, float d) {
    return op(InstructionClass::LoadStore, native_.constF4(a, b, c, d));
  }
  u4 constU4(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    return op(InstructionClass::LoadStore, native_.constU4(a, b, c, d));
  }
  u4 constU4(const std::array<std::uint32_t, 4>& w) {
    return op(InstructionClass::LoadStore, native_.constU4(w));
  }
  i4 constI4(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) {
    return op(InstructionClass::LoadStore, native_.constI4(a, b, c, d));
  }

  u4 asU4(f4 a) const { return {native_.asU4(a.value), a.ready}; }
  u4 asU4(i4 a) const { return {native_.asU4(a.value), a.ready}; }
  i4 asI4(f4 a) const { return {native_.asI4(a.value), a.ready}; }
  i4 asI4(u4 a) const { return {native_.asI4(a.value), a.ready}; }
  f4 asF4(u4 a) const { return {native_.asF4(a.value), a.ready}; }
  f4 asF4(i4 a) const { return {native_.asF4(a.value), a.ready}; }

  // ---- float arithmetic ---------------------------------------------------------------
  f4 add(f4 a, f4 b) { return op(InstructionClass::Float, native_.add(a.value, b.value), a, b); }
  f4 sub(f4 a, f4 b) { return op(InstructionClass::Float, native_.sub(a.value, b.value), a, b); }
  f4 mul(f4 a, f4 b) { return op(InstructionClass::Float, native_.mul(a.value, b.value), a, b); }
  f4 madd(f4 a, f4 b, f4 c) {
    return op(InstructionClass::Float, native_.madd(a.value, b.value, c.value), a, b, c);
  }
  f4 msub(f4 a, f4 b, f4 c) {
    return op(InstructionClass::Float, native_.msub(a.value, b.value, c.value), a, b, c);
  }
  f4 nmsub(f4 a, f4 b, f4 c) {
    return op(InstructionClass::Float, native_.nmsub(a.value, b.value, c.value), a, b, c);
  }
  f4 re(f4 a) { return estimateAndInterpolate(native_.re(a.value), a); }
  f4 rsqrte(f4 a) { return estimateAndInterpolate(native_.rsqrte(a.value), a); }
  // The same two instructions in two steps (frest/frsqest, then fi), so that an unrolled
  // loop can issue every copy's estimate before the interpolations (Unrolled::re, rsqrte).
  struct Estimate {
    NativeMachine::f4 value;
    std::uint64_t operandReady, estimateReady;
  };
  Estimate reEstimate(f4 a) {
    return {native_.re(a.value), a.ready, schedule(InstructionClass::Estimate, a.ready)};
  }
  Estimate rsqrteEstimate(f4 a) {
    return {native_.rsqrte(a.value), a.ready, schedule(InstructionClass::Estimate, a.ready)};
  }
  f4 interpolate(const Estimate& e) {
    return {e.value,
            schedule(InstructionClass::Interpolate, std::max(e.operandReady, e.estimateReady))};
  }

  // ---- integer arithmetic -------------------------------------------------------------
  u4 add(u4 a, u4 b) {
    return op(InstructionClass::FixedPoint, native_.add(a.value, b.value), a, b);
  }
  i4 add(i4 a, i4 b) {
    return op(InstructionClass::FixedPoint, native_.add(a.value, b.value), a, b);
  }
  u4 sub(u4 a, u4 b) {
    return op(InstructionClass::FixedPoint, native_.sub(a.value, b.value), a, b);
  }
  i4 sub(i4 a, i4 b) {
    return op(InstructionClass::FixedPoint, native_.sub(a.value, b.value), a, b);
  }

  // ---- compares ------------------------------------------------------------------------
  u4 cmpgt(f4 a, f4 b) {
    return op(InstructionClass::FixedPoint, native_.cmpgt(a.value, b.value), a, b);
  }
  u4 cmpgt(i4 a, i4 b) {
    return op(InstructionClass::FixedPoint, native_.cmpgt(a.value, b.value), a, b);
  }
  u4 cmpgt(u4 a, u4 b) {
    return op(InstructionClass::FixedPoint, native_.cmpgt(a.value, b.value), a, b);
  }
  u4 cmpeq(f4 a, f4 b) {
    return op(InstructionClass::FixedPoint, native_.cmpeq(a.value, b.value), a, b);
  }
  u4 cmpeq(i4 a, i4 b) {
    return op(InstructionClass::FixedPoint, native_.cmpeq(a.value, b.value), a, b);
  }
  u4 cmpeq(u4 a, u4 b) {
    return op(InstructionClass::FixedPoint, native_.cmpeq(a.value, b.value), a, b);
  }
  u4 cmpabsgt(f4 a, f4 b) {
    return op(InstructionClass::FixedPoint, native_.cmpabsgt(a.value, b.value), a, b);
  }

  // ---- select and logic ----------------------------------------------------------------
  u4 sel(u4 a, u4 b, u4 m) {
    return op(InstructionClass::FixedPoint, native_.sel(a.value, b.value, m.value), a, b, m);
  }
  i4 sel(i4 a, i4 b, u4 m) {
    return op(InstructionClass::FixedPoint, native_.sel(a.value, b.value, m.value), a, b, m);
  }
  f4 sel(f4 a, f4 b, u4 m) {
    return op(InstructionClass::FixedPoint, native_.sel(a.value, b.value, m.value), a, b, m);
  }
  template <class T>
  T bitAnd(T a, T b) {
    return op(InstructionClass::FixedPoint, native_.bitAnd(a.value, b.value), a, b);
  }
  template <class T>
  T bitOr(T a, T b) {
    return op(InstructionClass::FixedPoint, native_.bitOr(a.value, b.value), a, b);
  }
  template <class T>
  T bitXor(T a, T b) {
    return op(InstructionClass::FixedPoint, native_.bitXor(a.value, b.value), a, b);
  }
  template <class T>
  T andc(T a, T b) {
    return op(InstructionClass::FixedPoint, native_.andc(a.value, b.value), a, b);
  }
  template <class T>
  T nor(T a, T b) {
    return op(InstructionClass::FixedPoint, native_.nor(a.value, b.value), a, b);
  }

  // ---- conversions ---------------------------------------------------------------------
  f4 convtf(i4 a) { return op(InstructionClass::Convert, native_.convtf(a.value), a); }
  f4 convtf(u4 a) { return op(InstructionClass::Convert, native_.convtf(a.value), a); }
  i4 convts(f4 a) { return op(InstructionClass::Convert, native_.convts(a.value), a); }
  u4 convtu(f4 a) { return op(InstructionClass::Convert, native_.convtu(a.value), a); }

  // ---- shifts --------------------------------------------------------------------------
  u4 sl(u4 a, unsigned n) { return op(InstructionClass::Shift, native_.sl(a.value, n), a); }
  i4 sl(i4 a, unsigned n) { return op(InstructionClass::Shift, native_.sl(a.value, n), a); }
  u4 sr(u4 a, unsigned n) { return op(InstructionClass::Shift, native_.sr(a.value, n), a); }
  i4 sr(i4 a, unsigned n) { return op(InstructionClass::Shift, native_.sr(a.value, n), a); }
  u4 rl(u4 a, unsigned n) { return op(InstructionClass::Shift, native_.rl(a.value, n), a); }

  // ---- shuffles ------------------------------------------------------------------------
  template <class T>
  T shuffle(T a, T b, u4 pattern) {
    return op(InstructionClass::Shuffle, native_.shuffle(a.value, b.value, pattern.value), a, b,
              pattern);
  }
  template <class T>
  T splatLane(T a, int lane) {
    return op(InstructionClass::Shuffle, native_.splatLane(a.value, lane), a);
  }
  template <class T>
  std::array<T, 4> transpose(const std::array<T, 4>& rows) {
    using Native = decltype(T::value);
    const std::array<Native, 4> columns = native_.transpose(
        std::array<Native, 4>{rows[0].value, rows[1].value, rows[2].value, rows[3].value});
    // Round one interleaves rows (0,1) twice and rows (2,3) twice; round two combines
    // those halves into each column: eight shufb in all.
    std::array<std::uint64_t, 4> half;
    for (int j = 0; j < 4; ++j) {
      const int row = j < 2 ? 0 : 2;
      half[j] = schedule(InstructionClass::Shuffle, std::max(rows[row].ready, rows[row + 1].ready));
    }
    std::array<T, 4> out;
    for (int j = 0; j < 4; ++j) {
      const int pair = j < 2 ? 0 : 1;
      out[j] =
          T{columns[j], schedule(InstructionClass::Shuffle, std::max(half[pair], half[pair + 2]))};
    }
    return out;
  }

  // ---- min/max: compare + select --------------------------------------------------------
  template <class T>
  T min(T a, T b) {
    return sel(a, b, cmpgt(a, b));
  }
  template <class T>
  T max(T a, T b) {
    return sel(b, a, cmpgt(a, b));
  }

  // ---- lanes: one rotate/shuffle each; an extracted scalar's readiness is not tracked -----
  template <class T>
  auto extract(T a, int lane) {
    schedule(InstructionClass::Shuffle, a.ready);
    return native_.extract(a.value, lane);
  }
  template <class S, class T>
  T insert(S x, T a, int lane) {
    return op(InstructionClass::Shuffle, native_.insert(x, a.value, lane), a);
  }

  // ---- local store ---------------------------------------------------------------------
  f4 loadF4(std::span<const std::byte> ls, std::size_t byteOffset) {
    return op(InstructionClass::LoadStore, native_.loadF4(ls, byteOffset));
  }
  u4 loadU4(std::span<const std::byte> ls, std::size_t byteOffset) {
    return op(InstructionClass::LoadStore, native_.loadU4(ls, byteOffset));
  }
  i4 loadI4(std::span<const std::byte> ls, std::size_t byteOffset) {
    return op(InstructionClass::LoadStore, native_.loadI4(ls, byteOffset));
  }
  template <class T>
  void store(std::span<std::byte> ls, std::size_t byteOffset, T a) {
    native_.store(ls, byteOffset, a.value);
    schedule(InstructionClass::LoadStore, a.ready);
  }
  template <class T, std::size_t E>
  f4 loadF4(std::span<T, E> ls, std::size_t byteOffset) {
    return loadF4(std::span<const std::byte>(std::as_bytes(ls)), byteOffset);
  }
  template <class T, std::size_t E>
  u4 loadU4(std::span<T, E> ls, std::size_t byteOffset) {
    return loadU4(std::span<const std::byte>(std::as_bytes(ls)), byteOffset);
  }
  template <class T, std::size_t E>
  i4 loadI4(std::span<T, E> ls, std::size_t byteOffset) {
    return loadI4(std::span<const std::byte>(std::as_bytes(ls)), byteOffset);
  }
  template <class T, std::size_t E, class V>
  void store(std::span<T, E> ls, std::size_t byteOffset, V a) {
    store(std::span<std::byte>(std::as_writable_bytes(ls)), byteOffset, a);
  }

  // 4 quadword loads, 4 shuffles moving each word into its lane, 3 selects merging them.
  u4 gather4(std::span<const std::byte> table, u4 byteOffsets);
  // The same instructions in three steps, so that an unrolled loop can issue the loads of
  // all its copies before their shuffles, and those before the selects (Unrolled::gather4).
  struct GatherLoads {
    NativeMachine::u4 words;
    std::array<std::uint64_t, 4> ready;  // of the 4 quadwords
  };
  struct GatherPlaced {
    NativeMachine::u4 words;
    std::array<std::uint64_t, 4> ready;  // of the 4 words in their lanes
  };
  GatherLoads gatherLoads(std::span<const std::byte> table, u4 byteOffsets);  // 4 lqx
  GatherPlaced gatherPlace(const GatherLoads& loads);                         // 4 shufb
  u4 gatherMerge(const GatherPlaced& placed);                                 // 3 selb
  template <class T, std::size_t E>
  u4 gather4(std::span<T, E> table, u4 byteOffsets) {
    return gather4(std::span<const std::byte>(std::as_bytes(table)), byteOffsets);
  }

  // ---- control code ---------------------------------------------------------------------
  // A branch (odd pipe) whose direction is mispredicted when it differs from the hint: the
  // SPU predicts "not taken" unless hinted. A mispredict delays the next instruction.
  void branch(bool hinted, bool taken = true);
  // One instruction with no tracked operands or result (address arithmetic, loop counters).
  void scalarOp(Pipe pipe, std::uint32_t latency);

  // The next instruction issues no earlier than every result so far is ready, as after a
  // channel wait; the cycles skipped count as stalls.
  void drainPipeline();

  InstructionCounts counts() const;
  // Restarts the tallies; values made before keep their readiness but count as ready now.
  void reset();

  static std::array<float, 4> lanes(f4 a) { return NativeMachine::lanes(a.value); }
  static std::array<std::uint32_t, 4> lanes(u4 a) { return NativeMachine::lanes(a.value); }
  static std::array<std::int32_t, 4> lanes(i4 a) { return NativeMachine::lanes(a.value); }

  // The cycle, counted from the last reset(), at which `value` is ready (0 if it already was).
  template <class V>
  std::uint64_t readyAt(const Timed<V>& value) const {
    return std::max(value.ready, origin_) - origin_;
  }

  const SimdTimingTable& timing() const { return timing_; }

 private:
  template <class V, class... Operands>
  Timed<V> op(InstructionClass c, V value, const Operands&... operands) {
    std::uint64_t ready = 0;
    ((ready = std::max(ready, operands.ready)), ...);
    return {value, schedule(c, ready)};
  }
  f4 estimateAndInterpolate(NativeMachine::f4 value, f4 a);
  std::uint64_t schedule(InstructionClass c, std::uint64_t operandsReady) {
    return schedule(timing_[c], operandsReady);
  }
  // Issues one instruction; returns the cycle its result is ready.
  std::uint64_t schedule(const InstructionTiming& timing, std::uint64_t operandsReady);

  NativeMachine native_;
  SimdTimingTable timing_;
  std::uint64_t origin_ = 0;     // absolute cycle of the last reset
  std::uint64_t nextCycle_ = 0;  // earliest absolute cycle for an instruction that does not pair
  bool pairOpen_ = false;        // the last instruction was even, so an odd one may join its cycle
  std::uint64_t lastReady_ = 0;
  InstructionCounts tally_;
};

}  // namespace aof::spu
