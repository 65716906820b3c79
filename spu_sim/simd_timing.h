// Pipes and latencies of the SPU instruction classes the SIMD layer models.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace aof::spu {

enum class Pipe : std::uint8_t { Even, Odd };

struct InstructionTiming {
  Pipe pipe = Pipe::Even;
  std::uint32_t latency = 1;  // cycles from issue until the result can be used
};

// Instruction classes, each with the SPU instructions it stands for.
enum class InstructionClass : std::uint8_t {
  Float,        // fa, fs, fm, fma, fms, fnms
  Convert,      // csflt, cuflt, cflts, cfltu
  FixedPoint,   // a, sf, and, or, xor, andc, nor, selb, ceq, cgt, clgt, fcgt, fceq, fcmgt
  Shift,        // shli, rotmi, rotmai, roti
  LoadStore,    // lqd, lqx, stqd
  Shuffle,      // shufb, rotqby
  Estimate,     // frest, frsqest
  Interpolate,  // fi (the refinement step after an estimate)
  Branch,       // br, brz, brnz, bi
};
inline constexpr std::size_t kInstructionClassCount = 9;

// The default table (Cell Broadband Engine Programming Handbook / NOTES.md figures).
// A CountingMachine can be given another one.
struct SimdTimingTable {
  std::array<InstructionTiming, kInstructionClassCount> byClass = {{
      {Pipe::Even, 6},  // Float
      {Pipe::Even, 7},  // Convert
      {Pipe::Even, 2},  // FixedPoint
      {Pipe::Even, 4},  // Shift
      {Pipe::Odd, 6},   // LoadStore
      {Pipe::Odd, 4},   // Shuffle
      {Pipe::Odd, 4},   // Estimate
      {Pipe::Even, 7},  // Interpolate
      {Pipe::Odd, 1},   // Branch
  }};
  // Extra cycles before the next instruction after a mispredicted (unhinted taken) branch.
  std::uint32_t branchMispredictPenalty = 18;

  const InstructionTiming& operator[](InstructionClass c) const {
    return byClass[static_cast<std::size_t>(c)];
  }
};

}  // namespace aof::spu

namespace aof::spu {

// What a CountingMachine tallied since its last reset(); all zero from a NativeMachine.
// cycles == issueCycles + stallCycles always holds.
struct InstructionCounts {
  std::uint64_t even = 0;           // instructions issued on the even pipe
  std::uint64_t odd = 0;            // instructions issued on the odd pipe
  std::uint64_t issueCycles = 0;    // cycles in which at least one instruction issued
  std::uint64_t dualIssued = 0;     // even/odd pairs issued in one cycle
  std::uint64_t stallCycles = 0;    // cycles with nothing issued: operands not ready, mispredicts
  std::uint64_t mispredicts = 0;    // branches whose direction the hint did not predict
  std::uint64_t cycles = 0;         // cycle of the last issue + 1 (plus a pending branch penalty)
  std::uint64_t drainedCycles = 0;  // cycles, or later if a result is still in flight then

  std::uint64_t instructions() const { return even + odd; }
};

}  // namespace aof::spu
