// What one job's functional run did, in program order: the input of the timing replay.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "spu_sim/main_memory.h"

namespace aof::spu {

enum class DmaKind : std::uint8_t { Get, Put, GetList, PutList };

std::string_view dmaKindName(DmaKind kind);  // "get", "put", "getl", "putl"
inline bool isInbound(DmaKind kind) {
  return kind == DmaKind::Get || kind == DmaKind::GetList;
}

// PrefetchableInput ops are those a double-buffered SPU loop issues during the previous
// job; they form a prefix of the trace and hold only gets and compute.
enum class JobPhase : std::uint8_t { PrefetchableInput, Body };

// One contiguous piece of a transfer: the whole of a get/put, or one list element.
struct DmaElement {
  Ea ea = 0;
  std::uint32_t lsAddress = 0;
  std::uint32_t size = 0;
};

struct DmaCommandOp {
  DmaKind kind = DmaKind::Get;
  std::uint32_t tag = 0;
  std::uint32_t lsAddress = 0;  // of the first element
  Ea ea = 0;                    // of the first element
  std::uint32_t size = 0;       // all elements together
  std::vector<DmaElement> elements;
  std::string label;
};

struct WaitTagsOp {
  std::uint32_t tagMask = 0;
};

struct ComputeOp {
  std::uint64_t cycles = 0;
  std::string label;
};

struct TraceOp {
  JobPhase phase = JobPhase::Body;
  std::variant<DmaCommandOp, WaitTagsOp, ComputeOp> op;
};

// Functional tallies of a job, as the Mfc saw them.
struct JobDmaStats {
  std::uint32_t commands = 0;
  std::uint32_t listElements = 0;
  std::uint64_t bytesIn = 0;
  std::uint64_t bytesOut = 0;
  std::uint32_t waits = 0;
  std::uint32_t unwaitedCommands = 0;  // still pending at the end of the job, completed then
  std::uint32_t peakUnwaited = 0;      // most commands issued and not yet waited for at once
};

struct JobTrace {
  std::string label;
  std::vector<TraceOp> ops;
  JobDmaStats stats;
  std::uint32_t lsBytesUsed = 0;           // local store in use at the end, reserve included
  std::uint32_t prefetchInputLsBytes = 0;  // LS bytes the prefetchable gets write into
  // The op before which the replay issues the next job's prefetchable input on the same SPU
  // (Mfc::markNextJobPrefetch): a job over several tiles frees an input buffer set only when
  // its last tile begins. At or before the first body op: the body's start.
  std::size_t nextJobPrefetchOp = 0;
};

}  // namespace aof::spu
