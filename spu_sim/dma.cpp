#include "spu_sim/dma.h"

#include <algorithm>
#include <cstring>
#include <optional>
#include <sstream>

namespace aof::spu {
namespace {

struct CommandSite {
  DmaKind kind;
  std::string_view label;
  std::uint32_t tag;
  std::size_t listLength;  // 0 for get/put
};

constexpr std::size_t kWholeCommand = static_cast<std::size_t>(-1);  // not one list element

std::string hex(std::uint64_t value) {
  std::ostringstream out;
  out << "0x" << std::hex << value;
  return out.str();
}

DmaError commandError(const CommandSite& site, std::size_t element, std::uint64_t lsAddress, Ea ea,
                      std::uint64_t size, std::string_view rule) {
  std::ostringstream message;
  message << "DMA error in " << dmaKindName(site.kind) << " '" << site.label << "'";
  if (element != kWholeCommand) message << " element " << element << " of " << site.listLength;
  message << " (LS " << hex(lsAddress) << ", EA " << hex(ea) << ", size " << size << ", tag "
          << site.tag << "): " << rule;
  return DmaError(message.str());
}

bool isSmallTransferSize(std::uint32_t size) {
  return size == 1 || size == 2 || size == 4 || size == 8;
}

// The rule an element breaks, or nothing; the local-store and EA ranges are checked apart.
std::optional<std::string> sizeAndAlignmentRule(std::uint64_t lsAddress, Ea ea,
                                                std::uint32_t size) {
  if (size == 0) return "size 0 is not a transfer";
  if (size > kMaxDmaTransferBytes) {
    return "a transfer or list element moves at most " + std::to_string(kMaxDmaTransferBytes) +
           " bytes";
  }
  if (isSmallTransferSize(size)) {
    if (lsAddress % size != 0 || ea % size != 0) {
      return "a " + std::to_string(size) +
             "-byte transfer needs LS address and EA naturally aligned";
    }
    if ((lsAddress & 15) != (ea & 15)) {
      return "a transfer below 16 bytes needs LS address and EA with the same low 4 bits";
    }
    return std::nullopt;
  }
  if (size % 16 != 0)
    return std::string("size must be 1, 2, 4 or 8 bytes or a multiple of 16 bytes");
  if (lsAddress % 16 != 0 || ea % 16 != 0) {
    return std::string("a multiple-of-16-byte transfer needs LS address and EA 16-byte aligned");
  }
  return std::nullopt;
}

}  // namespace

Mfc::Mfc(LocalStore& localStore, MainMemory& memory) : localStore_(localStore), memory_(memory) {}

void Mfc::requireJob(std::string_view what) const {
  if (!inJob_)
    throw std::logic_error("Mfc::" + std::string(what) + " outside a job (call beginJob first)");
}

void Mfc::beginJob(std::string label) {
  if (inJob_) throw std::logic_error("Mfc::beginJob: job '" + trace_.label + "' has not ended");
  localStore_.reset();
  trace_ = JobTrace{};
  trace_.label = std::move(label);
  pending_.clear();
  prefetchBuffers_.clear();
  bodyStarted_ = false;
  inJob_ = true;
}

JobTrace Mfc::endJob() {
  requireJob("endJob");
  if (inPrefetchableInput_) throw std::logic_error("Mfc::endJob inside a PrefetchableInput scope");
  trace_.stats.unwaitedCommands = static_cast<std::uint32_t>(pending_.size());
  for (const Pending& command : pending_) complete(command);
  pending_.clear();
  trace_.lsBytesUsed = localStore_.used();
  for (const auto& [address, size] : prefetchBuffers_) trace_.prefetchInputLsBytes += size;
  inJob_ = false;
  return std::move(trace_);
}

void Mfc::append(TraceOp op) {
  if (op.phase == JobPhase::Body) bodyStarted_ = true;
  trace_.ops.push_back(std::move(op));
}

void Mfc::get(const LsBuffer& dst, std::uint32_t lsOffset, Ea ea, std::uint32_t size,
              std::uint32_t tag, std::string_view label) {
  const DmaListElement single{size, static_cast<std::uint32_t>(ea)};
  issue(DmaKind::Get, dst, lsOffset, ea, {&single, 1}, tag, label);
}

void Mfc::put(const LsBuffer& src, std::uint32_t lsOffset, Ea ea, std::uint32_t size,
              std::uint32_t tag, std::string_view label) {
  const DmaListElement single{size, static_cast<std::uint32_t>(ea)};
  issue(DmaKind::Put, src, lsOffset, ea, {&single, 1}, tag, label);
}

void Mfc::getl(const LsBuffer& dst, std::uint32_t lsOffset, Ea eaBase,
               std::span<const DmaListElement> list, std::uint32_t tag, std::string_view label) {
  issue(DmaKind::GetList, dst, lsOffset, eaBase, list, tag, label);
}

void Mfc::putl(const LsBuffer& src, std::uint32_t lsOffset, Ea eaBase,
               std::span<const DmaListElement> list, std::uint32_t tag, std::string_view label) {
  issue(DmaKind::PutList, src, lsOffset, eaBase, list, tag, label);
}

void Mfc::issue(DmaKind kind, const LsBuffer& buffer, std::uint32_t lsOffset, Ea eaBase,
                std::span<const DmaListElement> list, std::uint32_t tag, std::string_view label) {
  requireJob(dmaKindName(kind));
  const bool isList = kind == DmaKind::GetList || kind == DmaKind::PutList;
  if (inPrefetchableInput_ && !isInbound(kind)) {
    throw std::logic_error("Mfc: " + std::string(dmaKindName(kind)) + " '" + std::string(label) +
                           "' inside a PrefetchableInput scope (only gets are prefetchable)");
  }
  const CommandSite site{kind, label, tag, isList ? list.size() : 0};
  const std::uint64_t firstLs = std::uint64_t{buffer.lsAddress} + lsOffset;
  const Ea eaHigh = eaBase & 0xFFFF'FFFF'0000'0000ull;
  auto elementEa = [&](const DmaListElement& element) {
    return isList ? eaHigh | element.eaLow : eaBase;
  };
  const Ea firstEa = list.empty() ? eaBase : elementEa(list.front());
  const std::uint64_t firstSize = list.empty() ? 0 : list.front().size;

  if (tag >= kDmaTagCount) {
    throw commandError(site, kWholeCommand, firstLs, firstEa, firstSize,
                       "tag must be in 0.." + std::to_string(kDmaTagCount - 1));
  }
  if (isList && (list.empty() || list.size() > kMaxDmaListElements)) {
    throw commandError(site, kWholeCommand, firstLs, firstEa, firstSize,
                       "a DMA list holds 1.." + std::to_string(kMaxDmaListElements) +
                           " elements, this one " + std::to_string(list.size()));
  }
  const std::uint64_t bufferEnd = std::uint64_t{buffer.lsAddress} + buffer.size;
  if (bufferEnd > localStore_.capacity()) {
    throw commandError(site, kWholeCommand, firstLs, firstEa, firstSize,
                       "LS range of LsBuffer '" + buffer.name +
                           "' lies outside the local store (capacity " +
                           std::to_string(localStore_.capacity()) + " bytes)");
  }
  if (!localStore_.holds(buffer)) {
    throw commandError(site, kWholeCommand, firstLs, firstEa, firstSize,
                       "LsBuffer '" + buffer.name + "' is not allocated in the current job");
  }

  Pending command{kind, tag, {}};
  command.elements.reserve(list.size());
  std::uint64_t ls = firstLs;
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::uint32_t size = list[i].size;
    const Ea ea = elementEa(list[i]);
    const std::size_t index = isList ? i : kWholeCommand;
    if (auto rule = sizeAndAlignmentRule(ls, ea, size))
      throw commandError(site, index, ls, ea, size, *rule);
    if (ls + size > localStore_.capacity()) {
      throw commandError(site, index, ls, ea, size,
                         "LS range lies outside the local store (capacity " +
                             std::to_string(localStore_.capacity()) + " bytes)");
    }
    if (ls + size > bufferEnd) {
      throw commandError(site, index, ls, ea, size,
                         "LS range lies outside LsBuffer '" + buffer.name + "' [" +
                             hex(buffer.lsAddress) + ", " + hex(bufferEnd) + ")");
    }
    if (isList && std::uint64_t{list[i].eaLow} + size > (1ull << 32)) {
      throw commandError(
          site, index, ls, ea, size,
          "list element crosses a 4 GiB EA boundary (the EA high word is fixed per list)");
    }
    if (!memory_.translate(ea, size)) {
      throw commandError(site, index, ls, ea, size, "bus error: " + memory_.describe(ea, size));
    }
    command.elements.push_back(DmaElement{ea, static_cast<std::uint32_t>(ls), size});
    ls += size;
    total += size;
  }

  if (inPrefetchableInput_) {
    const std::pair<std::uint32_t, std::uint32_t> target{buffer.lsAddress, buffer.size};
    if (std::find(prefetchBuffers_.begin(), prefetchBuffers_.end(), target) ==
        prefetchBuffers_.end()) {
      prefetchBuffers_.push_back(target);
    }
  }
  JobDmaStats& stats = trace_.stats;
  ++stats.commands;
  if (isList) stats.listElements += static_cast<std::uint32_t>(list.size());
  (isInbound(kind) ? stats.bytesIn : stats.bytesOut) += total;

  DmaCommandOp op{kind,
                  tag,
                  static_cast<std::uint32_t>(firstLs),
                  firstEa,
                  static_cast<std::uint32_t>(total),
                  command.elements,
                  std::string(label)};
  append(
      TraceOp{inPrefetchableInput_ ? JobPhase::PrefetchableInput : JobPhase::Body, std::move(op)});
  pending_.push_back(std::move(command));
  stats.peakUnwaited = std::max(stats.peakUnwaited, static_cast<std::uint32_t>(pending_.size()));
}

void Mfc::complete(const Pending& command) {
  for (const DmaElement& element : command.elements) {
    const std::span<std::byte> local = localStore_.bytesAt(element.lsAddress, element.size);
    const std::span<std::byte> remote = *memory_.translate(element.ea, element.size);
    if (isInbound(command.kind)) {
      std::memcpy(local.data(), remote.data(), element.size);
    } else {
      std::memcpy(remote.data(), local.data(), element.size);
    }
  }
}

void Mfc::waitTags(std::uint32_t tagMask) {
  requireJob("waitTags");
  if (inPrefetchableInput_)
    throw std::logic_error("Mfc::waitTags inside a PrefetchableInput scope");
  if (tagMask == 0)
    throw DmaError("DMA error in waitTags (tag mask 0x0): the tag mask selects no tag group");
  auto waited = [tagMask](const Pending& command) { return (tagMask >> command.tag) & 1u; };
  for (const Pending& command : pending_) {
    if (waited(command)) complete(command);
  }
  std::erase_if(pending_, waited);
  ++trace_.stats.waits;
  append(TraceOp{JobPhase::Body, WaitTagsOp{tagMask}});
}

void Mfc::markNextJobPrefetch() {
  requireJob("markNextJobPrefetch");
  if (inPrefetchableInput_)
    throw std::logic_error("Mfc::markNextJobPrefetch inside a PrefetchableInput scope");
  trace_.nextJobPrefetchOp = trace_.ops.size();
}

void Mfc::recordCompute(std::uint64_t cycles, std::string_view label) {
  requireJob("recordCompute");
  if (cycles == 0) return;
  append(TraceOp{inPrefetchableInput_ ? JobPhase::PrefetchableInput : JobPhase::Body,
                 ComputeOp{cycles, std::string(label)}});
}

Mfc::PrefetchableInput::PrefetchableInput(Mfc& mfc) : mfc_(mfc) {
  mfc_.requireJob("PrefetchableInput");
  if (mfc_.inPrefetchableInput_) throw std::logic_error("Mfc: nested PrefetchableInput scope");
  if (mfc_.bodyStarted_) {
    throw std::logic_error("Mfc: PrefetchableInput after a body op of job '" + mfc_.trace_.label +
                           "' (the prefetchable input must come first)");
  }
  mfc_.inPrefetchableInput_ = true;
}

Mfc::PrefetchableInput::~PrefetchableInput() {
  mfc_.inPrefetchableInput_ = false;
}

}  // namespace aof::spu
