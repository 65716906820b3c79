#include "spu_sim/trace_json.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

namespace aof::spu {
namespace {

constexpr int kPid = 1;

// Track ids: SPU n uses tid 1 + n; its DMA lanes use 1000 * (n + 1) + lane.
int spuTid(std::uint32_t spu) {
  return 1 + static_cast<int>(spu);
}
int dmaTid(std::uint32_t spu, std::size_t lane) {
  return 1000 * (static_cast<int>(spu) + 1) + static_cast<int>(lane);
}

nlohmann::json metadata(const char* name, int tid, nlohmann::json args) {
  return {{"ph", "M"}, {"name", name}, {"pid", kPid}, {"tid", tid}, {"args", std::move(args)}};
}

struct Slice {
  int tid;
  double start;
  double end;
  std::string name;
  std::string category;
  nlohmann::json args;
};

}  // namespace

nlohmann::json chromeTrace(const Timeline& timeline) {
  std::vector<Slice> slices;
  auto label = [&](std::size_t job) {
    return job < timeline.jobs.size() && !timeline.jobs[job].label.empty()
               ? timeline.jobs[job].label
               : "job " + std::to_string(job);
  };
  for (const JobTiming& job : timeline.jobs) {
    const nlohmann::json args = {{"job", job.job},
                                 {"compute_cycles", job.computeCycles},
                                 {"dma_wait_cycles", job.dmaWaitCycles},
                                 {"queue_stall_cycles", job.queueStallCycles},
                                 {"bytes_in", job.bytesIn},
                                 {"bytes_out", job.bytesOut},
                                 {"commands", job.commands}};
    slices.push_back({spuTid(job.spu), job.start, job.end, label(job.job), "job", args});
    if (job.prefetchEnd > job.prefetchStart) {
      slices.push_back({spuTid(job.spu),
                        job.prefetchStart,
                        job.prefetchEnd,
                        "prefetch " + label(job.job),
                        "prefetch",
                        {{"job", job.job}}});
    }
  }
  for (const SpuSegment& segment : timeline.segments) {
    nlohmann::json args = {{"cycles", segment.end - segment.start}};
    if (segment.job != kNoJob) args["job"] = segment.job;
    slices.push_back(
        {spuTid(segment.spu), segment.start, segment.end,
         segment.label.empty() ? std::string(segmentKindName(segment.kind)) : segment.label,
         std::string(segmentKindName(segment.kind)), std::move(args)});
  }

  // Lane assignment: each transfer takes the lowest lane free at its start.
  std::vector<std::vector<double>> laneFree(timeline.spuCount);
  std::vector<std::size_t> order(timeline.transfers.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return timeline.transfers[a].start < timeline.transfers[b].start;
  });
  std::vector<std::size_t> spuLanes(timeline.spuCount, 0);
  for (std::size_t index : order) {
    const DmaTransfer& transfer = timeline.transfers[index];
    std::vector<double>& lanes = laneFree[transfer.spu];
    std::size_t lane = 0;
    while (lane < lanes.size() && lanes[lane] > transfer.start) ++lane;
    if (lane == lanes.size()) lanes.push_back(0);
    lanes[lane] = transfer.end;
    spuLanes[transfer.spu] = std::max(spuLanes[transfer.spu], lane + 1);
    slices.push_back({dmaTid(transfer.spu, lane),
                      transfer.start,
                      transfer.end,
                      std::string(dmaKindName(transfer.kind)) + " " + transfer.label,
                      "dma",
                      {{"job", transfer.job},
                       {"tag", transfer.tag},
                       {"bytes", transfer.bytes},
                       {"bus_bytes", transfer.busBytes},
                       {"elements", transfer.elements}}});
  }

  nlohmann::json events = nlohmann::json::array();
  events.push_back(metadata("process_name", 0, {{"name", "Cell SPUs (simulated)"}}));
  for (std::uint32_t s = 0; s < timeline.spuCount; ++s) {
    events.push_back(metadata("thread_name", spuTid(s), {{"name", "SPU " + std::to_string(s)}}));
    events.push_back(metadata("thread_sort_index", spuTid(s), {{"sort_index", 2 * s * 1000}}));
    for (std::size_t lane = 0; lane < std::max<std::size_t>(spuLanes[s], 1); ++lane) {
      std::string name = "SPU " + std::to_string(s) + " DMA";
      if (lane > 0) {
        name += ' ';
        name += std::to_string(lane + 1);
      }
      events.push_back(metadata("thread_name", dmaTid(s, lane), {{"name", name}}));
      events.push_back(metadata("thread_sort_index", dmaTid(s, lane),
                                {{"sort_index", 2 * s * 1000 + 1 + lane}}));
    }
  }
  // Parents before children: by track, start, then longer first.
  std::stable_sort(slices.begin(), slices.end(), [](const Slice& a, const Slice& b) {
    if (a.tid != b.tid) return a.tid < b.tid;
    if (a.start != b.start) return a.start < b.start;
    return a.end - a.start > b.end - b.start;
  });
  for (Slice& slice : slices) {
    events.push_back({{"ph", "X"},
                      {"name", std::move(slice.name)},
                      {"cat", std::move(slice.category)},
                      {"pid", kPid},
                      {"tid", slice.tid},
                      {"ts", timeline.cyclesToMicroseconds(slice.start)},
                      {"dur", timeline.cyclesToMicroseconds(slice.end - slice.start)},
                      {"args", std::move(slice.args)}});
  }
  return {{"traceEvents", std::move(events)},
          {"displayTimeUnit", "ns"},
          {"otherData",
           {{"frame_cycles", timeline.frameCycles},
            {"frame_ms", timeline.frameMs()},
            {"utilisation", timeline.utilisation()},
            {"dma_wait_share", timeline.dmaWaitShare()},
            {"clock_hz", timeline.clockHz}}}};
}

void writeChromeTrace(const Timeline& timeline, std::ostream& out) {
  out << chromeTrace(timeline).dump() << '\n';
}

}  // namespace aof::spu
