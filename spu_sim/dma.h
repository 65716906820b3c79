// The MFC: one simulated SPU's DMA engine between its local store and main memory.
#pragma once

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "spu_sim/job_trace.h"
#include "spu_sim/local_store.h"
#include "spu_sim/main_memory.h"

namespace aof::spu {

inline constexpr std::uint32_t kMaxDmaTransferBytes = 16384;
inline constexpr std::uint32_t kMaxDmaListElements = 2048;
inline constexpr std::uint32_t kDmaTagCount = 32;

// One element of a DMA list, laid out as mfc_list_element_t (minus the stall-and-notify
// bit, which is not modelled): the transfer size, then the low 32 bits of its EA.
struct DmaListElement {
  std::uint32_t size = 0;
  std::uint32_t eaLow = 0;
};
static_assert(sizeof(DmaListElement) == 8);

// A command that breaks an MFC rule; the message names the command and the rule.
// Bus errors (an EA range outside every region) are DmaErrors whose rule starts "bus error".
class DmaError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Issues commands shaped like the Cell SDK's mfc_get/mfc_put/mfc_getl/mfc_putl and
// mfc_write_tag_mask + mfc_read_tag_status_all, checks every MFC rule at issue, and records
// the job's JobTrace. Bytes move when their tag is waited on (or at endJob), so reading a
// buffer before waiting reads what was there before.
class Mfc {
 public:
  Mfc(LocalStore& localStore, MainMemory& memory);
  Mfc(const Mfc&) = delete;
  Mfc& operator=(const Mfc&) = delete;

  // Starts a job: resets the local store and opens an empty trace.
  void beginJob(std::string label);
  // Completes the commands not waited for (counted as unwaited) and returns the trace.
  JobTrace endJob();
  bool inJob() const { return inJob_; }

  LocalStore& localStore() { return localStore_; }

  // Main memory -> local store: `size` bytes from `ea` to dst.lsAddress + lsOffset.
  void get(const LsBuffer& dst, std::uint32_t lsOffset, Ea ea, std::uint32_t size,
           std::uint32_t tag, std::string_view label);
  // Local store -> main memory.
  void put(const LsBuffer& src, std::uint32_t lsOffset, Ea ea, std::uint32_t size,
           std::uint32_t tag, std::string_view label);
  // List forms: element i moves list[i].size bytes at EA (eaBase's high word | list[i].eaLow);
  // its LS address is the previous element's LS address plus the previous element's size.
  void getl(const LsBuffer& dst, std::uint32_t lsOffset, Ea eaBase,
            std::span<const DmaListElement> list, std::uint32_t tag, std::string_view label);
  void putl(const LsBuffer& src, std::uint32_t lsOffset, Ea eaBase,
            std::span<const DmaListElement> list, std::uint32_t tag, std::string_view label);

  // Blocks (in simulated time) until every command in the masked tag groups is complete.
  void waitTags(std::uint32_t tagMask);

  // Marks the point of the body from which the next job's prefetchable input may be issued
  // (JobTrace::nextJobPrefetchOp): where this job has stopped using one of its input buffer
  // sets. Without a mark: the start of the body.
  void markNextJobPrefetch();

  // Appends a compute segment of `cycles` SPU cycles to the trace.
  void recordCompute(std::uint64_t cycles, std::string_view label);

  // While alive, the commands and compute issued are the job's prefetchable input: what a
  // double-buffered loop issues during the previous job. Only gets and compute are allowed,
  // and only before the first body op of the job.
  class PrefetchableInput {
   public:
    explicit PrefetchableInput(Mfc& mfc);
    ~PrefetchableInput();
    PrefetchableInput(const PrefetchableInput&) = delete;
    PrefetchableInput& operator=(const PrefetchableInput&) = delete;

   private:
    Mfc& mfc_;
  };

 private:
  struct Pending {
    DmaKind kind;
    std::uint32_t tag;
    std::vector<DmaElement> elements;
  };

  void issue(DmaKind kind, const LsBuffer& buffer, std::uint32_t lsOffset, Ea eaBase,
             std::span<const DmaListElement> list, std::uint32_t tag, std::string_view label);
  void complete(const Pending& command);
  void append(TraceOp op);
  void requireJob(std::string_view what) const;

  LocalStore& localStore_;
  MainMemory& memory_;
  bool inJob_ = false;
  bool inPrefetchableInput_ = false;
  bool bodyStarted_ = false;
  JobTrace trace_;
  std::vector<Pending> pending_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> prefetchBuffers_;  // (lsAddress, size)
};

}  // namespace aof::spu
