#include "spu_sim/timing.h"

#include <algorithm>
#include <deque>
#include <limits>
#include <stdexcept>
#include <string>
#include <variant>

#include "spu_sim/memory_bus.h"

namespace aof::spu {

std::uint64_t busBytes(Ea ea, std::uint32_t size, std::uint32_t lineBytes) {
  if (size == 0) return 0;
  if (lineBytes <= 1) return size;
  const std::uint64_t firstLine = ea / lineBytes;
  const std::uint64_t lastLine = (ea + size - 1) / lineBytes;
  return (lastLine - firstLine + 1) * lineBytes;
}

namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

void validate(const TimingConfig& config) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("TimingConfig: ") + what);
  };
  require(config.spuCount >= 1, "spuCount must be at least 1");
  require(config.clockHz > 0, "clockHz must be positive");
  require(config.atomicFetchCycles >= 0, "atomicFetchCycles must not be negative");
  require(config.dmaLatencyCycles >= 0, "dmaLatencyCycles must not be negative");
  require(config.spuBandwidthBytesPerSecond > 0, "spuBandwidthBytesPerSecond must be positive");
  require(config.memoryBandwidthBytesPerSecond > 0,
          "memoryBandwidthBytesPerSecond must be positive");
  require(config.listElementOverheadCycles >= 0, "listElementOverheadCycles must not be negative");
  require(config.queueDepth >= 1, "queueDepth must be at least 1");
}

// Index of the first body op; throws unless the prefetchable ops form a prefix of gets and
// compute.
std::size_t bodyBegin(const JobTrace& trace, std::size_t job) {
  std::size_t begin = 0;
  while (begin < trace.ops.size() && trace.ops[begin].phase == JobPhase::PrefetchableInput) {
    const auto* command = std::get_if<DmaCommandOp>(&trace.ops[begin].op);
    if (std::holds_alternative<WaitTagsOp>(trace.ops[begin].op) ||
        (command && !isInbound(command->kind))) {
      throw std::invalid_argument("job " + std::to_string(job) + " '" + trace.label + "' op " +
                                  std::to_string(begin) +
                                  ": only gets and compute can be prefetchable input");
    }
    ++begin;
  }
  for (std::size_t i = begin; i < trace.ops.size(); ++i) {
    if (trace.ops[i].phase == JobPhase::PrefetchableInput) {
      throw std::invalid_argument("job " + std::to_string(job) + " '" + trace.label + "' op " +
                                  std::to_string(i) + ": prefetchable input after a body op");
    }
    if (const auto* command = std::get_if<DmaCommandOp>(&trace.ops[i].op);
        command && command->elements.empty()) {
      throw std::invalid_argument("job " + std::to_string(job) + " '" + trace.label + "' op " +
                                  std::to_string(i) + ": DMA command without elements");
    }
  }
  return begin;
}

class Replay {
 public:
  Replay(const std::vector<JobTrace>& traces, const TimingConfig& config)
      : traces_(traces),
        config_(config),
        bus_(config.spuCount, config.memoryBandwidthBytesPerSecond / config.clockHz,
             config.spuBandwidthBytesPerSecond / config.clockHz),
        spus_(config.spuCount) {
    timeline_.spuCount = config.spuCount;
    timeline_.clockHz = config.clockHz;
    timeline_.spus.resize(config.spuCount);
    timeline_.jobs.resize(traces.size());
    for (std::size_t j = 0; j < traces.size(); ++j) {
      bodyBegin_.push_back(bodyBegin(traces[j], j));
      timeline_.jobs[j].job = j;
      timeline_.jobs[j].label = traces[j].label;
    }
    for (Spu& spu : spus_)
      spu.actions.push_back(Action{Action::Fetch, kNoJob, JobPhase::Body, true});
  }

  Timeline run() {
    std::vector<std::size_t> finished;
    while (true) {
      for (std::uint32_t s = 0; s < spus_.size(); ++s) {
        if (spus_[s].status == Status::Busy && spus_[s].wake <= now_)
          spus_[s].status = Status::Ready;
      }
      for (std::uint32_t s = 0; s < spus_.size(); ++s) {
        if (spus_[s].status == Status::Ready) step(s);
      }
      double next = bus_.nextEventTime();
      for (const Spu& spu : spus_) {
        if (spu.status == Status::Busy) next = std::min(next, spu.wake);
      }
      if (next == kNever) break;
      finished.clear();
      bus_.advanceTo(next, finished);
      now_ = next;
      for (std::size_t command : finished) completeElement(command);
      for (std::uint32_t s = 0; s < spus_.size(); ++s) resumeIfSatisfied(s);
    }
    for (std::uint32_t s = 0; s < spus_.size(); ++s) {
      if (spus_[s].status != Status::Done)
        throw std::logic_error("timing replay: SPU " + std::to_string(s) + " stuck");
    }
    finishTotals();
    return std::move(timeline_);
  }

 private:
  struct Action {
    enum Kind { Fetch, Ops, Drain } kind;
    std::size_t job;  // Ops: whose ops; Fetch: the job whose body follows (kNoJob for the first)
    JobPhase phase;
    bool first;
    // Ops: the part of the phase's ops to run, [from, to); kWholePhase: all of them.
    std::size_t from = kWholePhase, to = kWholePhase;
  };
  static constexpr std::size_t kWholePhase = std::numeric_limits<std::size_t>::max();

  // Where job's body lets the next job's prefetchable input be issued (JobTrace).
  std::size_t nextPrefetchPoint(std::size_t job) const {
    return std::clamp(traces_[job].nextJobPrefetchOp, bodyBegin_[job], traces_[job].ops.size());
  }
  enum class Status { Ready, Busy, WaitingTags, WaitingQueue, WaitingDrain, Done };
  struct Spu {
    Status status = Status::Ready;
    double wake = 0;   // Busy until then
    double since = 0;  // Waiting* since then
    std::size_t stalledJob = kNoJob;
    std::uint32_t waitMask = 0;
    std::deque<Action> actions;
    std::size_t opIndex = 0;
    bool opsStarted = false;
    std::size_t lastJob = kNoJob;
    std::vector<std::size_t> outstanding;  // commands not complete, in issue order
  };
  struct Command {
    std::uint32_t spu;
    std::size_t job;
    std::uint32_t tag;
    std::size_t elementsLeft;
    std::size_t transfer;  // index in timeline_.transfers
  };

  void addSegment(std::uint32_t s, SegmentKind kind, JobPhase phase, std::size_t job, double start,
                  double end, std::string label) {
    if (end > start || kind == SegmentKind::AtomicFetch) {
      timeline_.segments.push_back(SpuSegment{s, kind, phase, job, start, end, std::move(label)});
    }
  }

  void fetch(std::uint32_t s, const Action& action) {
    Spu& spu = spus_[s];
    const std::size_t job = nextJob_ < traces_.size() ? nextJob_++ : kNoJob;
    std::vector<Action> follow;
    const Action prefetch{Action::Ops, job, JobPhase::PrefetchableInput, false};
    if (config_.doubleBuffering) {
      if (action.first) {
        if (job != kNoJob) follow = {prefetch, Action{Action::Fetch, job, JobPhase::Body, false}};
      } else if (job != kNoJob) {
        // The body of action.job up to its prefetch point, the next job's prefetch, the rest.
        const std::size_t begin = bodyBegin_[action.job], point = nextPrefetchPoint(action.job);
        if (point > begin)
          follow.push_back(Action{Action::Ops, action.job, JobPhase::Body, false, begin, point});
        follow.push_back(prefetch);
        follow.push_back(Action{Action::Ops, action.job, JobPhase::Body, false, point,
                                traces_[action.job].ops.size()});
        follow.push_back(Action{Action::Fetch, job, JobPhase::Body, false});
      } else {
        follow = {Action{Action::Ops, action.job, JobPhase::Body, false},
                  Action{Action::Drain, action.job, JobPhase::Body, false}};
      }
    } else if (job != kNoJob) {
      follow = {prefetch, Action{Action::Ops, job, JobPhase::Body, false},
                Action{Action::Fetch, job, JobPhase::Body, false}};
    } else if (spu.lastJob != kNoJob) {
      follow = {Action{Action::Drain, spu.lastJob, JobPhase::Body, false}};
    }
    for (auto it = follow.rbegin(); it != follow.rend(); ++it) spu.actions.push_front(*it);

    if (job != kNoJob) {
      JobTiming& timing = timeline_.jobs[job];
      timing.spu = s;
      timing.fetchStart = now_;
      ++timeline_.spus[s].jobs;
      spu.lastJob = job;
    }
    const double end = now_ + config_.atomicFetchCycles;
    addSegment(
        s, SegmentKind::AtomicFetch, JobPhase::Body, job, now_, end,
        job != kNoJob ? "fetch job " + std::to_string(job) : std::string("fetch: no job left"));
    timeline_.spus[s].atomicCycles += config_.atomicFetchCycles;
    spu.status = Status::Busy;
    spu.wake = end;
  }

  void issue(std::uint32_t s, std::size_t job, const DmaCommandOp& op) {
    const std::size_t id = commands_.size();
    std::uint64_t charged = 0;
    const bool isList = op.kind == DmaKind::GetList || op.kind == DmaKind::PutList;
    for (std::size_t i = 0; i < op.elements.size(); ++i) {
      const DmaElement& element = op.elements[i];
      const std::uint64_t bytes = busBytes(element.ea, element.size, config_.lineBytes);
      charged += bytes;
      const double stagger =
          isList ? static_cast<double>(i) * config_.listElementOverheadCycles : 0.0;
      bus_.add(id, s, now_ + stagger + config_.dmaLatencyCycles, static_cast<double>(bytes));
    }
    commands_.push_back(Command{s, job, op.tag, op.elements.size(), timeline_.transfers.size()});
    timeline_.transfers.push_back(DmaTransfer{s, job, op.kind, op.tag, now_, now_, op.size, charged,
                                              static_cast<std::uint32_t>(op.elements.size()),
                                              op.label});
    spus_[s].outstanding.push_back(id);
    JobTiming& timing = timeline_.jobs[job];
    ++timing.commands;
    (isInbound(op.kind) ? timing.bytesIn : timing.bytesOut) += op.size;
  }

  bool tagsOutstanding(std::uint32_t s, std::size_t job, std::uint32_t mask) const {
    for (std::size_t id : spus_[s].outstanding) {
      if (commands_[id].job == job && ((mask >> commands_[id].tag) & 1u)) return true;
    }
    return false;
  }

  // Runs ops of the front action until the SPU blocks or the ops run out; true when done.
  bool runOps(std::uint32_t s, const Action& action) {
    Spu& spu = spus_[s];
    const JobTrace& trace = traces_[action.job];
    JobTiming& timing = timeline_.jobs[action.job];
    const bool body = action.phase == JobPhase::Body;
    const std::size_t phaseBegin = body ? bodyBegin_[action.job] : 0;
    const std::size_t phaseEnd = body ? trace.ops.size() : bodyBegin_[action.job];
    const std::size_t begin = action.from == kWholePhase ? phaseBegin : action.from;
    const std::size_t end = action.to == kWholePhase ? phaseEnd : action.to;
    if (!spu.opsStarted) {
      spu.opsStarted = true;
      spu.opIndex = begin;
      if (begin == phaseBegin) (body ? timing.start : timing.prefetchStart) = now_;
    }
    while (spu.opIndex < end) {
      const TraceOp& traceOp = trace.ops[spu.opIndex];
      if (const auto* command = std::get_if<DmaCommandOp>(&traceOp.op)) {
        if (spu.outstanding.size() >= config_.queueDepth) {
          block(s, Status::WaitingQueue, action.job);
          return false;
        }
        issue(s, action.job, *command);
      } else if (const auto* wait = std::get_if<WaitTagsOp>(&traceOp.op)) {
        if (tagsOutstanding(s, action.job, wait->tagMask)) {
          block(s, Status::WaitingTags, action.job);
          spu.waitMask = wait->tagMask;
          return false;
        }
      } else {
        const auto& compute = std::get<ComputeOp>(traceOp.op);
        const double cycles = static_cast<double>(compute.cycles);
        ++spu.opIndex;
        if (cycles > 0) {
          addSegment(s, SegmentKind::Compute, action.phase, action.job, now_, now_ + cycles,
                     compute.label);
          timing.computeCycles += cycles;
          timeline_.spus[s].computeCycles += cycles;
          spu.status = Status::Busy;
          spu.wake = now_ + cycles;
          return false;
        }
        continue;
      }
      ++spu.opIndex;
    }
    if (end == phaseEnd) (body ? timing.end : timing.prefetchEnd) = now_;
    spu.opsStarted = false;
    return true;
  }

  void block(std::uint32_t s, Status status, std::size_t job) {
    spus_[s].status = status;
    spus_[s].since = now_;
    spus_[s].stalledJob = job;
  }

  void step(std::uint32_t s) {
    Spu& spu = spus_[s];
    while (spu.status == Status::Ready) {
      if (spu.actions.empty()) {
        spu.status = Status::Done;
        timeline_.spus[s].finish = now_;
        return;
      }
      const Action action = spu.actions.front();
      switch (action.kind) {
        case Action::Fetch:
          spu.actions.pop_front();
          fetch(s, action);
          break;
        case Action::Ops:
          if (runOps(s, action)) spu.actions.pop_front();
          break;
        case Action::Drain:
          if (spu.outstanding.empty()) {
            spu.actions.pop_front();
          } else {
            block(s, Status::WaitingDrain, action.job);
          }
          break;
      }
    }
  }

  void completeElement(std::size_t id) {
    Command& command = commands_[id];
    if (--command.elementsLeft > 0) return;
    timeline_.transfers[command.transfer].end = now_;
    std::erase(spus_[command.spu].outstanding, id);
  }

  void resumeIfSatisfied(std::uint32_t s) {
    Spu& spu = spus_[s];
    SpuTiming& totals = timeline_.spus[s];
    const double stalled = now_ - spu.since;
    switch (spu.status) {
      case Status::WaitingTags: {
        if (tagsOutstanding(s, spu.stalledJob, spu.waitMask)) return;
        JobTiming& job = timeline_.jobs[spu.stalledJob];
        addSegment(s, SegmentKind::DmaWait, JobPhase::Body, spu.stalledJob, spu.since, now_,
                   "wait tags 0x" + hexMask(spu.waitMask));
        job.dmaWaitCycles += stalled;
        totals.dmaWaitCycles += stalled;
        break;
      }
      case Status::WaitingQueue: {
        if (spu.outstanding.size() >= config_.queueDepth) return;
        JobTiming& job = timeline_.jobs[spu.stalledJob];
        const JobPhase phase = spu.actions.front().phase;
        addSegment(s, SegmentKind::QueueStall, phase, spu.stalledJob, spu.since, now_,
                   "MFC queue full");
        job.queueStallCycles += stalled;
        totals.queueStallCycles += stalled;
        break;
      }
      case Status::WaitingDrain:
        if (!spu.outstanding.empty()) return;
        addSegment(s, SegmentKind::Drain, JobPhase::Body, spu.stalledJob, spu.since, now_,
                   "final drain");
        totals.dmaWaitCycles += stalled;
        break;
      default:
        return;
    }
    spu.status = Status::Ready;
  }

  static std::string hexMask(std::uint32_t mask) {
    static const char digits[] = "0123456789abcdef";
    std::string out;
    do {
      out.insert(out.begin(), digits[mask & 15u]);
      mask >>= 4;
    } while (mask != 0);
    return out;
  }

  void finishTotals() {
    double frame = 0;
    for (const SpuTiming& spu : timeline_.spus) frame = std::max(frame, spu.finish);
    timeline_.frameCycles = frame;
    for (SpuTiming& spu : timeline_.spus) {
      spu.busyCycles =
          spu.computeCycles + spu.dmaWaitCycles + spu.queueStallCycles + spu.atomicCycles;
      spu.idleCycles = std::max(0.0, frame - spu.busyCycles);
    }
  }

  const std::vector<JobTrace>& traces_;
  const TimingConfig& config_;
  MemoryBus bus_;
  std::vector<Spu> spus_;
  std::vector<std::size_t> bodyBegin_;
  std::vector<Command> commands_;
  std::size_t nextJob_ = 0;
  double now_ = 0;
  Timeline timeline_;
};

}  // namespace

Timeline simulate(const std::vector<JobTrace>& jobsInTileOrder, const TimingConfig& config) {
  validate(config);
  return Replay(jobsInTileOrder, config).run();
}

}  // namespace aof::spu
