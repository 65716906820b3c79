// The SPU-shaped SIMD layer: kernels are templates over a machine M, run either on the
// NativeMachine (fast) or on the CountingMachine (same values, plus an SPU cycle count).
//
//   template <class M> void shade(M& m, ...) { typename M::f4 x = m.madd(a, b, c); ... }
#pragma once

#include <concepts>
#include <cstddef>
#include <span>

#include "spu_sim/simd_counting.h"
#include "spu_sim/simd_native.h"
#include "spu_sim/simd_timing.h"

namespace aof::spu {

// The part of the machine interface every kernel relies on; both machines satisfy it.
template <class M>
concept SpuMachine = requires(M& m, typename M::f4 f, typename M::u4 u, typename M::i4 i,
                              std::span<const std::byte> ls, std::span<std::byte> out) {
  { m.splats(1.0f) } -> std::same_as<typename M::f4>;
  { m.madd(f, f, f) } -> std::same_as<typename M::f4>;
  { m.add(i, i) } -> std::same_as<typename M::i4>;
  { m.cmpgt(f, f) } -> std::same_as<typename M::u4>;
  { m.sel(f, f, u) } -> std::same_as<typename M::f4>;
  { m.shuffle(u, u, u) } -> std::same_as<typename M::u4>;
  { m.convtf(i) } -> std::same_as<typename M::f4>;
  { m.loadF4(ls, std::size_t{0}) } -> std::same_as<typename M::f4>;
  { m.gather4(ls, u) } -> std::same_as<typename M::u4>;
  m.store(out, std::size_t{0}, f);
  m.branch(true);
  m.scalarOp(Pipe::Even, 2u);
  m.drainPipeline();
  { m.counts() } -> std::same_as<InstructionCounts>;
  m.reset();
};

static_assert(SpuMachine<NativeMachine>);
static_assert(SpuMachine<CountingMachine>);

}  // namespace aof::spu
