#include "spu_sim/simd.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

namespace aof::spu {
namespace {

// ---- native vs counting: bit-identical results ------------------------------------------

struct RawInputs {
  std::array<float, 4> fa, fb, fc;
  std::array<std::uint32_t, 4> ua, ub, uc, pattern, offsets;
  std::array<std::int32_t, 4> ia, ib;
  unsigned count;
  int lane;
  float scalar;
};

float randomFloat(std::mt19937& rng) {
  const int kind = std::uniform_int_distribution<int>(0, 19)(rng);
  switch (kind) {
    case 0:
      return 0.0f;
    case 1:
      return -0.0f;
    case 2:
      return std::numeric_limits<float>::quiet_NaN();
    case 3:
      return std::numeric_limits<float>::infinity();
    case 4:
      return std::uniform_real_distribution<float>(-6e9f, 6e9f)(rng);  // saturating converts
    case 5:
      return std::bit_cast<float>(static_cast<std::uint32_t>(rng()));
    case 6:
      return std::uniform_real_distribution<float>(-1.0f, 1.0f)(rng);
    default:
      return std::uniform_real_distribution<float>(-1000.0f, 1000.0f)(rng);
  }
}

RawInputs randomInputs(std::mt19937& rng) {
  RawInputs in{};
  for (int j = 0; j < 4; ++j) {
    in.fa[j] = randomFloat(rng);
    in.fb[j] = randomFloat(rng);
    in.fc[j] = randomFloat(rng);
    in.ua[j] = rng();
    in.ub[j] = rng();
    in.uc[j] = rng();
    in.pattern[j] = rng();
    in.offsets[j] = 4 * std::uniform_int_distribution<std::uint32_t>(0, 63)(rng);
    in.ia[j] = static_cast<std::int32_t>(rng());
    in.ib[j] = j == 0 ? in.ia[j] : static_cast<std::int32_t>(rng());
  }
  in.fb[1] = in.fa[1];  // some equal lanes for cmpeq
  in.count = std::uniform_int_distribution<unsigned>(0, 40)(rng);
  in.lane = std::uniform_int_distribution<int>(0, 3)(rng);
  in.scalar = randomFloat(rng);
  return in;
}

template <class M>
struct Values {
  typename M::f4 fa, fb, fc;
  typename M::u4 ua, ub, uc, pattern, offsets;
  typename M::i4 ia, ib;
  unsigned count;
  int lane;
  float scalar;
  std::uint32_t scalarBits;
  std::span<const std::byte> table;
  std::span<std::byte> scratch;
};

struct alignas(128) Memory {
  std::array<std::byte, 256> table;
  std::array<std::byte, 64> scratch;
};

template <class M>
Values<M> load(M& m, const RawInputs& in, Memory& memory) {
  auto f = [&](const std::array<float, 4>& v) { return m.constF4(v[0], v[1], v[2], v[3]); };
  auto u = [&](const std::array<std::uint32_t, 4>& v) { return m.constU4(v[0], v[1], v[2], v[3]); };
  auto i = [&](const std::array<std::int32_t, 4>& v) { return m.constI4(v[0], v[1], v[2], v[3]); };
  return {f(in.fa),      f(in.fb),      f(in.fc),     u(in.ua),      u(in.ub), u(in.uc),
          u(in.pattern), u(in.offsets), i(in.ia),     i(in.ib),      in.count, in.lane,
          in.scalar,     in.ua[0],      memory.table, memory.scratch};
}

template <class T>
void appendBits(std::vector<std::uint32_t>& bits, const T& value) {
  if constexpr (std::is_arithmetic_v<T>) {
    bits.push_back(std::bit_cast<std::uint32_t>(value));
  } else if constexpr (requires {
                         value.size();
                         value[0];
                       }) {
    for (const auto& element : value) appendBits(bits, element);
  } else {
    const auto lanes = NativeMachine::lanes(value);
    for (auto lane : lanes) bits.push_back(std::bit_cast<std::uint32_t>(lane));
  }
}

template <class T>
std::vector<std::uint32_t> bitsOf(const T& value) {
  std::vector<std::uint32_t> bits;
  if constexpr (requires { value.ready; }) {
    appendBits(bits, value.value);
  } else if constexpr (requires { value[0].ready; }) {
    for (const auto& element : value) appendBits(bits, element.value);
  } else {
    appendBits(bits, value);
  }
  return bits;
}

template <class Op>
void expectSameBits(const char* name, Op op) {
  std::mt19937 rng(12345);
  for (int iteration = 0; iteration < 300; ++iteration) {
    const RawInputs in = randomInputs(rng);
    Memory memory;
    for (std::size_t b = 0; b < memory.table.size(); ++b) memory.table[b] = std::byte(rng());
    Memory memoryCopy = memory;
    NativeMachine native;
    CountingMachine counting;
    auto nativeValues = load(native, in, memory);
    auto countingValues = load(counting, in, memoryCopy);
    const auto expected = bitsOf(op(native, nativeValues));
    const auto actual = bitsOf(op(counting, countingValues));
    ASSERT_EQ(expected, actual) << name << " differs at iteration " << iteration;
    ASSERT_EQ(0,
              std::memcmp(memory.scratch.data(), memoryCopy.scratch.data(), memory.scratch.size()))
        << name;
  }
}

#define EXPECT_SAME_BITS(expr) expectSameBits(#expr, [](auto& m, auto& v) { return expr; })

TEST(SimdMachines, BitIdenticalOnRandomInputsForEveryOp) {
  EXPECT_SAME_BITS(m.splats(v.scalar));
  EXPECT_SAME_BITS(m.splats(v.scalarBits));
  EXPECT_SAME_BITS(m.splats(std::int32_t(v.scalarBits)));
  EXPECT_SAME_BITS(m.add(v.fa, v.fb));
  EXPECT_SAME_BITS(m.sub(v.fa, v.fb));
  EXPECT_SAME_BITS(m.mul(v.fa, v.fb));
  EXPECT_SAME_BITS(m.madd(v.fa, v.fb, v.fc));
  EXPECT_SAME_BITS(m.msub(v.fa, v.fb, v.fc));
  EXPECT_SAME_BITS(m.nmsub(v.fa, v.fb, v.fc));
  EXPECT_SAME_BITS(m.re(v.fa));
  EXPECT_SAME_BITS(m.rsqrte(v.fa));
  EXPECT_SAME_BITS(m.add(v.ua, v.ub));
  EXPECT_SAME_BITS(m.add(v.ia, v.ib));
  EXPECT_SAME_BITS(m.sub(v.ua, v.ub));
  EXPECT_SAME_BITS(m.sub(v.ia, v.ib));
  EXPECT_SAME_BITS(m.cmpgt(v.fa, v.fb));
  EXPECT_SAME_BITS(m.cmpgt(v.ia, v.ib));
  EXPECT_SAME_BITS(m.cmpgt(v.ua, v.ub));
  EXPECT_SAME_BITS(m.cmpeq(v.fa, v.fb));
  EXPECT_SAME_BITS(m.cmpeq(v.ia, v.ib));
  EXPECT_SAME_BITS(m.cmpeq(v.ua, v.ub));
  EXPECT_SAME_BITS(m.cmpabsgt(v.fa, v.fb));
  EXPECT_SAME_BITS(m.sel(v.fa, v.fb, v.uc));
  EXPECT_SAME_BITS(m.sel(v.ua, v.ub, v.uc));
  EXPECT_SAME_BITS(m.sel(v.ia, v.ib, v.uc));
  EXPECT_SAME_BITS(m.bitAnd(v.ua, v.ub));
  EXPECT_SAME_BITS(m.bitOr(v.ua, v.ub));
  EXPECT_SAME_BITS(m.bitXor(v.ua, v.ub));
  EXPECT_SAME_BITS(m.andc(v.ua, v.ub));
  EXPECT_SAME_BITS(m.nor(v.ua, v.ub));
  EXPECT_SAME_BITS(m.bitAnd(v.ia, v.ib));
  EXPECT_SAME_BITS(m.nor(v.ia, v.ib));
  EXPECT_SAME_BITS(m.bitAnd(v.fa, v.fb));
  EXPECT_SAME_BITS(m.bitOr(v.fa, v.fb));
  EXPECT_SAME_BITS(m.bitXor(v.fa, v.fb));
  EXPECT_SAME_BITS(m.andc(v.fa, v.fb));
  EXPECT_SAME_BITS(m.nor(v.fa, v.fb));
  EXPECT_SAME_BITS(m.convtf(v.ia));
  EXPECT_SAME_BITS(m.convtf(v.ua));
  EXPECT_SAME_BITS(m.convts(v.fa));
  EXPECT_SAME_BITS(m.convtu(v.fa));
  EXPECT_SAME_BITS(m.sl(v.ua, v.count));
  EXPECT_SAME_BITS(m.sl(v.ia, v.count));
  EXPECT_SAME_BITS(m.sr(v.ua, v.count));
  EXPECT_SAME_BITS(m.sr(v.ia, v.count));
  EXPECT_SAME_BITS(m.rl(v.ua, v.count));
  EXPECT_SAME_BITS(m.shuffle(v.ua, v.ub, v.pattern));
  EXPECT_SAME_BITS(m.shuffle(v.fa, v.fb, v.pattern));
  EXPECT_SAME_BITS(m.shuffle(v.ia, v.ib, v.pattern));
  EXPECT_SAME_BITS(m.splatLane(v.fa, v.lane));
  EXPECT_SAME_BITS(m.splatLane(v.ua, v.lane));
  EXPECT_SAME_BITS(m.splatLane(v.ia, v.lane));
  EXPECT_SAME_BITS(m.transpose(std::array{v.fa, v.fb, v.fc, v.fa}));
  EXPECT_SAME_BITS(m.transpose(std::array{v.ua, v.ub, v.uc, v.pattern}));
  EXPECT_SAME_BITS(m.min(v.fa, v.fb));
  EXPECT_SAME_BITS(m.max(v.fa, v.fb));
  EXPECT_SAME_BITS(m.min(v.ia, v.ib));
  EXPECT_SAME_BITS(m.max(v.ia, v.ib));
  EXPECT_SAME_BITS(m.min(v.ua, v.ub));
  EXPECT_SAME_BITS(m.max(v.ua, v.ub));
  EXPECT_SAME_BITS(m.extract(v.fa, v.lane));
  EXPECT_SAME_BITS(m.extract(v.ua, v.lane));
  EXPECT_SAME_BITS(m.extract(v.ia, v.lane));
  EXPECT_SAME_BITS(m.insert(v.scalar, v.fa, v.lane));
  EXPECT_SAME_BITS(m.insert(v.scalarBits, v.ua, v.lane));
  EXPECT_SAME_BITS(m.insert(std::int32_t(v.scalarBits), v.ia, v.lane));
  EXPECT_SAME_BITS(m.asF4(v.ua));
  EXPECT_SAME_BITS(m.asU4(v.fa));
  EXPECT_SAME_BITS(m.asI4(v.fa));
  EXPECT_SAME_BITS(m.loadF4(v.table, 16 * std::size_t(v.lane)));
  EXPECT_SAME_BITS(m.loadU4(v.table, 32));
  EXPECT_SAME_BITS(m.loadI4(v.table, 240));
  EXPECT_SAME_BITS((m.store(v.scratch, 16 * std::size_t(v.lane), v.fa),
                    m.loadF4(v.scratch, 16 * std::size_t(v.lane))));
  EXPECT_SAME_BITS((m.store(v.scratch, 0, v.ia), m.loadU4(v.scratch, 0)));
  EXPECT_SAME_BITS(m.gather4(v.table, v.offsets));
}

// ---- the native values are the SPU's ----------------------------------------------------

NativeMachine n;

TEST(NativeMachine, SelectTakesBWhereMaskBitsAreSet) {
  const auto r = n.lanes(n.sel(n.constU4(0x00000000, 0xffffffff, 0x12345678, 0),
                               n.constU4(0xffffffff, 0, 0xffff0000, 7),
                               n.constU4(0x0f0f0f0f, 0xffffffff, 0xff00ff00, 0)));
  EXPECT_EQ(r[0], 0x0f0f0f0fu);
  EXPECT_EQ(r[1], 0u);
  EXPECT_EQ(r[2], 0xff340078u);
  EXPECT_EQ(r[3], 0u);
}

TEST(NativeMachine, ShuffleBytesAndSpecialCodes) {
  const auto a = n.constU4(0x03020100, 0x07060504, 0x0b0a0908, 0x0f0e0d0c);
  const auto b = n.constU4(0x13121110, 0x17161514, 0x1b1a1918, 0x1f1e1d1c);
  // byte 0 <- b's byte 5, byte 1 <- a's byte 0, byte 2 <- 0x00, byte 3 <- 0xff; then 0x80s.
  const auto r =
      n.lanes(n.shuffle(a, b, n.constU4(0xc0800015u, 0xe0e0e0e0u, 0x1f1e1d1cu, 0x03020100u)));
  EXPECT_EQ(r[0], 0xff000015u);
  EXPECT_EQ(r[1], 0x80808080u);
  EXPECT_EQ(r[2], 0x1f1e1d1cu);
  EXPECT_EQ(r[3], 0x03020100u);
  const auto w = n.lanes(n.shuffle(a, b, n.constU4(wordShufflePattern(7, 0, 5, 2))));
  EXPECT_EQ(w[0], 0x1f1e1d1cu);
  EXPECT_EQ(w[1], 0x03020100u);
  EXPECT_EQ(w[2], 0x17161514u);
  EXPECT_EQ(w[3], 0x0b0a0908u);
}

TEST(NativeMachine, ConversionsTruncateAndSaturate) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto s = n.lanes(n.convts(n.constF4(-2.75f, 3e9f, -3e9f, nan)));
  EXPECT_EQ(s[0], -2);
  EXPECT_EQ(s[1], INT32_MAX);
  EXPECT_EQ(s[2], INT32_MIN);
  EXPECT_EQ(s[3], 0);
  const auto u = n.lanes(n.convtu(n.constF4(-5.0f, 3e9f, 5e9f, 7.9f)));
  EXPECT_EQ(u[0], 0u);
  EXPECT_EQ(u[1], 3000000000u);
  EXPECT_EQ(u[2], UINT32_MAX);
  EXPECT_EQ(u[3], 7u);
  std::mt19937 rng(7);
  for (int i = 0; i < 1000; ++i) {
    const std::uint32_t x = rng();
    EXPECT_EQ(n.lanes(n.convtf(n.splats(x)))[0], static_cast<float>(x)) << x;
  }
  EXPECT_EQ(n.lanes(n.convtf(n.splats(std::int32_t{-7})))[0], -7.0f);
}

TEST(NativeMachine, ComparesMinMaxAndFusedForms) {
  const auto a = n.constF4(1, -5, 2, 0);
  const auto b = n.constF4(2, 3, 2, -0.5f);
  EXPECT_EQ(n.lanes(n.cmpgt(a, b)), (std::array<std::uint32_t, 4>{0, 0, 0, 0xffffffff}));
  EXPECT_EQ(n.lanes(n.cmpabsgt(a, b)), (std::array<std::uint32_t, 4>{0, 0xffffffff, 0, 0}));
  EXPECT_EQ(n.lanes(n.cmpeq(a, b)), (std::array<std::uint32_t, 4>{0, 0, 0xffffffff, 0}));
  EXPECT_EQ(n.lanes(n.cmpgt(n.splats(0x80000000u), n.splats(1u)))[0], 0xffffffffu);
  EXPECT_EQ(n.lanes(n.min(a, b)), (std::array<float, 4>{1, -5, 2, -0.5f}));
  EXPECT_EQ(n.lanes(n.max(a, b)), (std::array<float, 4>{2, 3, 2, 0}));
  EXPECT_EQ(n.lanes(n.nmsub(a, b, n.splats(10.0f))), (std::array<float, 4>{8, 25, 6, 10}));
  EXPECT_EQ(n.lanes(n.msub(a, b, n.splats(1.0f))), (std::array<float, 4>{1, -16, 3, -1}));
  EXPECT_NEAR(n.lanes(n.re(n.splats(3.0f)))[0], 1.0f / 3.0f, 1e-3f);
  EXPECT_NEAR(n.lanes(n.rsqrte(n.splats(4.0f)))[0], 0.5f, 1e-3f);
}

TEST(NativeMachine, ShiftsTransposeLanesGather) {
  EXPECT_EQ(n.lanes(n.sr(n.splats(std::int32_t{-16}), 2))[0], -4);
  EXPECT_EQ(n.lanes(n.sr(n.splats(0x80000000u), 31))[0], 1u);
  EXPECT_EQ(n.lanes(n.sl(n.splats(1u), 32))[0], 0u);
  EXPECT_EQ(n.lanes(n.rl(n.splats(0x80000001u), 1))[0], 3u);
  const auto t = n.transpose({n.constF4(0, 1, 2, 3), n.constF4(4, 5, 6, 7), n.constF4(8, 9, 10, 11),
                              n.constF4(12, 13, 14, 15)});
  EXPECT_EQ(n.lanes(t[1]), (std::array<float, 4>{1, 5, 9, 13}));
  EXPECT_EQ(n.extract(n.constF4(0, 1, 2, 3), 2), 2.0f);
  EXPECT_EQ(n.lanes(n.insert(9.0f, n.constF4(0, 1, 2, 3), 3)), (std::array<float, 4>{0, 1, 2, 9}));
  EXPECT_EQ(n.lanes(n.splatLane(n.constF4(0, 1, 2, 3), 1)), (std::array<float, 4>{1, 1, 1, 1}));
  EXPECT_THROW(n.extract(n.splats(1.0f), 4), std::out_of_range);

  alignas(16) std::array<std::uint32_t, 32> table;
  for (std::uint32_t i = 0; i < table.size(); ++i) table[i] = 100 + i;
  const auto g = n.lanes(n.gather4(std::span(table), n.constU4(4 * 31, 0, 4 * 5, 4 * 5)));
  EXPECT_EQ(g, (std::array<std::uint32_t, 4>{131, 100, 105, 105}));
}

TEST(SimdMachines, MisalignedOrOutOfRangeLocalStoreAccessThrows) {
  alignas(16) std::array<std::byte, 64> bytes{};
  CountingMachine c;
  EXPECT_THROW(n.loadF4(std::span(bytes), 4), QuadwordAccessError);
  EXPECT_THROW(c.loadF4(std::span(bytes), 8), QuadwordAccessError);
  EXPECT_THROW(n.loadF4(std::span(bytes), 64), QuadwordAccessError);
  EXPECT_THROW(c.store(std::span(bytes), 56, c.splats(1.0f)), QuadwordAccessError);
  EXPECT_THROW(n.loadU4(std::span(bytes).subspan(4), 0), QuadwordAccessError);
  EXPECT_THROW(n.gather4(std::span(bytes), n.constU4(0, 2, 4, 8)), QuadwordAccessError);
  EXPECT_THROW(c.gather4(std::span(bytes), c.constU4(0, 64, 4, 8)), QuadwordAccessError);
  EXPECT_NO_THROW(n.loadF4(std::span(bytes), 48));
}

// ---- the counting schedule, by hand -----------------------------------------------------

struct Operands {
  CountingMachine::f4 a, b, c;
};
Operands readyOperands(CountingMachine& m) {
  Operands o{m.splats(1.0f), m.splats(0.5f), m.splats(0.25f)};
  m.reset();  // the operands count as ready at cycle 0
  return o;
}

TEST(CountingMachine, FourDependentMaddsTake24CyclesDrained) {
  CountingMachine m;
  auto [a, b, x] = readyOperands(m);
  for (int i = 0; i < 4; ++i) x = m.madd(x, a, b);
  const InstructionCounts c = m.counts();
  EXPECT_EQ(c.even, 4u);
  EXPECT_EQ(c.odd, 0u);
  EXPECT_EQ(c.drainedCycles, 24u);
  EXPECT_EQ(c.cycles, 19u);  // issues at 0, 6, 12, 18
  EXPECT_EQ(c.stallCycles, 15u);
  EXPECT_EQ(m.readyAt(x), 24u);
}

TEST(CountingMachine, FourIndependentMaddsIssueInFourCycles) {
  CountingMachine m;
  auto [a, b, c] = readyOperands(m);
  for (int i = 0; i < 4; ++i) m.madd(a, b, c);
  const InstructionCounts k = m.counts();
  EXPECT_EQ(k.cycles, 4u);
  EXPECT_EQ(k.issueCycles, 4u);
  EXPECT_EQ(k.stallCycles, 0u);
  EXPECT_EQ(k.drainedCycles, 3u + 6u);
}

TEST(CountingMachine, EvenThenOddIndependentPairDualIssues) {
  CountingMachine m;
  auto [a, b, c] = readyOperands(m);
  const auto u = m.asU4(c);
  m.add(a, b);         // even
  m.shuffle(u, u, u);  // odd, same cycle
  InstructionCounts k = m.counts();
  EXPECT_EQ(k.dualIssued, 1u);
  EXPECT_EQ(k.cycles, 1u);
  EXPECT_EQ(k.even, 1u);
  EXPECT_EQ(k.odd, 1u);

  m.reset();
  m.shuffle(u, u, u);  // odd first: no pairing
  m.add(a, b);
  EXPECT_EQ(m.counts().dualIssued, 0u);
  EXPECT_EQ(m.counts().cycles, 2u);

  m.reset();
  m.add(a, b);
  m.shuffle(u, u, u);
  m.shuffle(u, u, u);  // the pair is taken
  EXPECT_EQ(m.counts().dualIssued, 1u);
  EXPECT_EQ(m.counts().cycles, 2u);
}

TEST(CountingMachine, DependentOddDoesNotPair) {
  CountingMachine m;
  const auto u = m.splats(1u);
  m.reset();
  const auto sum = m.add(u, u);  // fixed point: ready at 2
  m.splatLane(sum, 0);           // needs the sum: issues at 2
  EXPECT_EQ(m.counts().dualIssued, 0u);
  EXPECT_EQ(m.counts().cycles, 3u);
  EXPECT_EQ(m.counts().stallCycles, 1u);
}

TEST(CountingMachine, LoadThenDependentMaddWaitsSixCycles) {
  alignas(16) std::array<float, 4> data{1, 2, 3, 4};
  CountingMachine m;
  auto [a, b, c] = readyOperands(m);
  const auto v = m.loadF4(std::span(data), 0);
  EXPECT_EQ(m.readyAt(v), 6u);
  const auto r = m.madd(v, a, b);
  EXPECT_EQ(m.readyAt(r), 12u);  // issued at 6
  const InstructionCounts k = m.counts();
  EXPECT_EQ(k.cycles, 7u);
  EXPECT_EQ(k.stallCycles, 5u);
  EXPECT_EQ(k.odd, 1u);
  EXPECT_EQ(k.even, 1u);
}

TEST(CountingMachine, EstimatesAreFrestPlusFi) {
  CountingMachine m;
  auto [a, b, c] = readyOperands(m);
  const auto r = m.re(a);
  EXPECT_EQ(m.counts().odd, 1u);
  EXPECT_EQ(m.counts().even, 1u);
  EXPECT_EQ(m.readyAt(r), 4u + 7u);
}

TEST(CountingMachine, ComposedOperationsCountTheirInstructions) {
  CountingMachine m;
  auto [a, b, c] = readyOperands(m);
  m.min(a, b);
  EXPECT_EQ(m.counts().even, 2u);  // fcgt + selb
  m.reset();
  m.transpose(std::array{a, b, c, a});
  EXPECT_EQ(m.counts().odd, 8u);
  EXPECT_EQ(m.counts().even, 0u);
  m.reset();
  alignas(16) std::array<std::uint32_t, 16> table{};
  m.gather4(std::span(table), m.asU4(m.bitXor(a, a)));
  EXPECT_EQ(m.counts().odd, 8u);        // 4 lqx + 4 shufb
  EXPECT_EQ(m.counts().even, 1u + 3u);  // the xor + 3 selb
}

TEST(CountingMachine, UnhintedTakenBranchCostsTheMispredictPenalty) {
  CountingMachine m;
  m.branch(true);
  EXPECT_EQ(m.counts().cycles, 1u);
  EXPECT_EQ(m.counts().mispredicts, 0u);
  m.reset();
  m.branch(false);
  EXPECT_EQ(m.counts().cycles, 1u + 18u);
  EXPECT_EQ(m.counts().mispredicts, 1u);
  m.reset();
  m.branch(false, false);  // not taken, as predicted
  EXPECT_EQ(m.counts().cycles, 1u);
  m.reset();
  m.scalarOp(Pipe::Even, 2);
  m.scalarOp(Pipe::Odd, 4);
  EXPECT_EQ(m.counts().dualIssued, 1u);
  EXPECT_EQ(m.counts().drainedCycles, 4u);
}

TEST(CountingMachine, DrainPipelineWaitsForResultsInFlight) {
  CountingMachine m;
  auto [a, b, c] = readyOperands(m);
  m.madd(a, b, c);  // ready at 6
  m.drainPipeline();
  EXPECT_EQ(m.counts().cycles, 6u);
  m.add(a, b);  // issues at 6
  EXPECT_EQ(m.counts().cycles, 7u);
  EXPECT_EQ(m.counts().cycles, m.counts().issueCycles + m.counts().stallCycles);
}

TEST(CountingMachine, CustomTimingTable) {
  SimdTimingTable table;
  table.byClass[static_cast<std::size_t>(InstructionClass::Float)].latency = 10;
  CountingMachine m(table);
  auto [a, b, x] = readyOperands(m);
  x = m.madd(x, a, b);
  x = m.madd(x, a, b);
  EXPECT_EQ(m.counts().drainedCycles, 20u);
}

template <class M>
typename M::f4 chainLoop(M& m, typename M::f4 x, typename M::f4 a, typename M::f4 b,
                         int iterations) {
  for (int i = 0; i < iterations; ++i) {
    x = m.madd(x, a, b);
    m.branch(true);
  }
  return x;
}

template <class M>
void streamLoop(M& m, std::span<float> data, typename M::f4 a, typename M::f4 b, int iterations) {
  for (int i = 0; i < iterations; ++i) {
    const std::size_t offset = 16 * std::size_t(i % 8);
    m.store(data, offset, m.madd(m.loadF4(data, offset), a, b));
    m.scalarOp(Pipe::Even, 2);
    m.branch(true);
  }
}

TEST(CountingMachine, DoublingTheIterationsDoublesTheCycles) {
  CountingMachine m;
  auto [a, b, x] = readyOperands(m);
  chainLoop(m, x, a, b, 10);
  const auto ten = m.counts();
  m.reset();
  chainLoop(m, x, a, b, 20);
  const auto twenty = m.counts();
  EXPECT_EQ(twenty.drainedCycles, 2 * ten.drainedCycles);
  EXPECT_EQ(twenty.instructions(), 2 * ten.instructions());
  EXPECT_EQ(ten.dualIssued, 10u);  // each branch pairs with its madd

  alignas(16) std::array<float, 32> data{};
  m.reset();
  streamLoop(m, std::span(data), a, b, 100);
  const double hundred = static_cast<double>(m.counts().drainedCycles);
  m.reset();
  streamLoop(m, std::span(data), a, b, 200);
  EXPECT_NEAR(static_cast<double>(m.counts().drainedCycles) / hundred, 2.0, 0.02);
}

TEST(CountingMachine, CyclesAreIssueCyclesPlusStalls) {
  std::mt19937 rng(99);
  CountingMachine m;
  auto [a, b, x] = readyOperands(m);
  alignas(16) std::array<float, 16> data{};
  for (int i = 0; i < 500; ++i) {
    switch (rng() % 5) {
      case 0:
        x = m.madd(x, a, b);
        break;
      case 1:
        a = m.loadF4(std::span(data), 16 * (rng() % 4));
        break;
      case 2:
        b = m.asF4(m.shuffle(m.asU4(a), m.asU4(b), m.asU4(x)));
        break;
      case 3:
        m.branch(rng() % 2, rng() % 2);
        break;
      default:
        x = m.re(x);
        break;
    }
  }
  const InstructionCounts k = m.counts();
  EXPECT_EQ(k.cycles, k.issueCycles + k.stallCycles);
  EXPECT_EQ(k.instructions(), k.issueCycles + k.dualIssued);
  EXPECT_GE(k.drainedCycles, k.cycles);
}

TEST(NativeMachine, CountsNothing) {
  NativeMachine m;
  auto x = chainLoop(m, m.splats(1.0f), m.splats(1.0f), m.splats(1.0f), 10);
  EXPECT_EQ(m.lanes(x)[0], 11.0f);
  EXPECT_EQ(m.counts().instructions(), 0u);
  EXPECT_EQ(m.counts().drainedCycles, 0u);
}

}  // namespace
}  // namespace aof::spu
