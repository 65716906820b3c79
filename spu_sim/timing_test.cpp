#include "spu_sim/timing.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "spu_sim/dma.h"
#include "spu_sim/trace_json.h"

namespace aof::spu {
namespace {

constexpr Ea kBase = MainMemory::kFirstRegionEa;
constexpr double kBytesPerCycle = 25.6e9 / 3.2e9;  // 8

TraceOp command(JobPhase phase, DmaKind kind, Ea ea, std::uint32_t size, std::uint32_t tag,
                std::string label) {
  return {
      phase,
      DmaCommandOp{kind, tag, 0x8000, ea, size, {DmaElement{ea, 0x8000, size}}, std::move(label)}};
}
TraceOp get(Ea ea, std::uint32_t size, std::uint32_t tag = 0) {
  return command(JobPhase::Body, DmaKind::Get, ea, size, tag, "in");
}
TraceOp prefetchGet(Ea ea, std::uint32_t size, std::uint32_t tag = 0) {
  return command(JobPhase::PrefetchableInput, DmaKind::Get, ea, size, tag, "in");
}
TraceOp put(Ea ea, std::uint32_t size, std::uint32_t tag = 1) {
  return command(JobPhase::Body, DmaKind::Put, ea, size, tag, "out");
}
TraceOp wait(std::uint32_t mask) {
  return {JobPhase::Body, WaitTagsOp{mask}};
}
TraceOp compute(std::uint64_t cycles) {
  return {JobPhase::Body, ComputeOp{cycles, "shade"}};
}

JobTrace job(std::vector<TraceOp> ops, std::string label = "tile") {
  return JobTrace{std::move(label), std::move(ops), {}, 0, 0};
}

TimingConfig spus(std::uint32_t count) {
  TimingConfig config;
  config.spuCount = count;
  return config;
}

TEST(Timing, BusBytesCountWholeLines) {
  EXPECT_EQ(busBytes(kBase, 128, 128), 128u);
  EXPECT_EQ(busBytes(kBase + 16, 128, 128), 256u);
  EXPECT_EQ(busBytes(kBase, 16, 128), 128u);
  EXPECT_EQ(busBytes(kBase + 120, 16, 128), 256u);
  EXPECT_EQ(busBytes(kBase, 16384, 128), 16384u);
  EXPECT_EQ(busBytes(kBase, 0, 128), 0u);
}

TEST(Timing, OneGetIsLatencyPlusBytesOverBandwidth) {
  const Timeline t = simulate({job({get(kBase, 16384), wait(1)})}, spus(1));
  ASSERT_EQ(t.jobs.size(), 1u);
  const JobTiming& j = t.jobs[0];
  EXPECT_DOUBLE_EQ(j.end - j.start, 320 + 16384 / kBytesPerCycle);
  EXPECT_DOUBLE_EQ(j.dmaWaitCycles, 320 + 16384 / kBytesPerCycle);
  EXPECT_DOUBLE_EQ(j.start, 2 * 300.0);  // its fetch, then the fetch that found no next job
  EXPECT_DOUBLE_EQ(t.frameCycles, j.end);
  EXPECT_EQ(j.bytesIn, 16384u);
  EXPECT_EQ(j.commands, 1u);
  ASSERT_EQ(t.transfers.size(), 1u);
  EXPECT_DOUBLE_EQ(t.transfers[0].end - t.transfers[0].start, 320 + 2048);
  EXPECT_NEAR(t.frameMs(), (600 + 2368) / 3.2e9 * 1e3, 1e-12);
}

TEST(Timing, UnalignedTransferCostsAnExtraLine) {
  const Timeline aligned = simulate({job({get(kBase, 4096), wait(1)})}, spus(1));
  const Timeline unaligned = simulate({job({get(kBase + 16, 4096), wait(1)})}, spus(1));
  EXPECT_DOUBLE_EQ(unaligned.jobs[0].dmaWaitCycles - aligned.jobs[0].dmaWaitCycles,
                   128 / kBytesPerCycle);
  EXPECT_EQ(unaligned.transfers[0].busBytes, 4096u + 128u);
}

TEST(Timing, TwoSpusShareTheMemoryBandwidth) {
  const std::vector<JobTrace> jobs = {job({get(kBase, 16384), wait(1)}),
                                      job({get(kBase + 16384, 16384), wait(1)})};
  const Timeline shared = simulate(jobs, spus(2));
  for (const JobTiming& j : shared.jobs) EXPECT_NEAR(j.dmaWaitCycles, 320 + 2 * 2048, 1e-6);
  EXPECT_NE(shared.jobs[0].spu, shared.jobs[1].spu);

  TimingConfig wide = spus(2);
  wide.memoryBandwidthBytesPerSecond = 51.2e9;  // now each SPU's own limit binds
  const Timeline capped = simulate(jobs, wide);
  for (const JobTiming& j : capped.jobs) EXPECT_NEAR(j.dmaWaitCycles, 320 + 2048, 1e-6);
}

TEST(Timing, BandwidthIsReSharedWhenATransferEnds) {
  // A 4 KiB and a 16 KiB transfer start together on two SPUs: they share 8 B/cycle until
  // the small one ends (after 4096 / 4 cycles), then the big one runs alone at 8 B/cycle.
  const Timeline t = simulate(
      {job({get(kBase, 4096), wait(1)}), job({get(kBase + 4096, 16384), wait(1)})}, spus(2));
  EXPECT_NEAR(t.jobs[0].dmaWaitCycles, 320 + 1024, 1e-6);
  EXPECT_NEAR(t.jobs[1].dmaWaitCycles, 320 + 1024 + (16384 - 4096) / 8.0, 1e-6);
}

TEST(Timing, DmaBoundAndComputeBound) {
  auto frame = [](std::uint64_t computeCycles) {
    std::vector<JobTrace> jobs;
    for (int i = 0; i < 60; ++i) {
      std::vector<TraceOp> ops;
      for (int k = 0; k < 4; ++k) ops.push_back(prefetchGet(kBase + 16384 * (4 * i + k), 16384));
      ops.insert(ops.end(),
                 {wait(1), compute(computeCycles), put(kBase + 16384 * i, 16384), wait(2)});
      jobs.push_back(job(ops));
    }
    return simulate(jobs);
  };
  const Timeline dmaBound = frame(200);
  const Timeline computeBound = frame(1000000);
  EXPECT_GT(dmaBound.dmaWaitShare(), 0.7);
  EXPECT_LT(dmaBound.utilisation(), 0.05);
  EXPECT_LT(computeBound.dmaWaitShare(), 0.05);
  EXPECT_GT(computeBound.utilisation(), 0.9);
  // DMA bound: the frame is about all the bytes over the memory bandwidth.
  const double bytes = 60.0 * 5 * 16384;
  EXPECT_GT(dmaBound.frameCycles, bytes / kBytesPerCycle);
  EXPECT_LT(dmaBound.frameCycles, 1.2 * bytes / kBytesPerCycle);
}

std::vector<JobTrace> doubleBufferedJobs() {
  std::vector<JobTrace> jobs;
  for (int i = 0; i < 4; ++i) {
    jobs.push_back(job({prefetchGet(kBase + 16384 * i, 16384, 0), wait(1), compute(10000),
                        put(kBase + 65536 + 4096 * i, 4096, 1), wait(2)}));
  }
  return jobs;
}

TEST(Timing, DoubleBufferingHidesTheNextJobsInput) {
  const Timeline overlapped = simulate(doubleBufferedJobs(), spus(1));
  TimingConfig serial = spus(1);
  serial.doubleBuffering = false;
  const Timeline sequential = simulate(doubleBufferedJobs(), serial);
  const double putWait = 320 + 4096 / kBytesPerCycle;
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_NEAR(overlapped.jobs[k].dmaWaitCycles, putWait, 1e-6) << "job " << k;
    EXPECT_NEAR(sequential.jobs[k].dmaWaitCycles, putWait + 320 + 16384 / kBytesPerCycle, 1e-6)
        << "job " << k;
    // Job k's input was issued before job k-1's body began.
    EXPECT_LE(overlapped.jobs[k].prefetchEnd, overlapped.jobs[k - 1].start);
  }
  // Three of the four input transfers are hidden; job 0's input shares the bus with job 1's.
  EXPECT_LT(overlapped.frameCycles, sequential.frameCycles - 5000);
}

TEST(Timing, TheNextJobsPrefetchWaitsForItsMarkInTheBody) {
  // Job 0 works on two tiles: its second tile's input arrives during the first; only when the
  // second begins (op 4) is an input set free for job 1's prefetch.
  auto twoTiles = [](std::size_t mark) {
    JobTrace t = job({prefetchGet(kBase, 16384), get(kBase + 16384, 16384, 6), wait(1),
                      compute(5000), wait(1u << 6), compute(5000)});
    t.nextJobPrefetchOp = mark;
    return t;
  };
  const JobTrace next = job({prefetchGet(kBase + 65536, 16384), wait(1), compute(100)});
  const Timeline marked = simulate({twoTiles(4), next}, spus(1));
  EXPECT_GE(marked.jobs[1].prefetchStart, marked.jobs[0].start + 5000);
  EXPECT_LE(marked.jobs[1].prefetchStart, marked.jobs[0].end - 5000);
  EXPECT_GE(marked.jobs[0].end, marked.jobs[0].start + 10000);
  const Timeline atStart = simulate({twoTiles(0), next}, spus(1));
  EXPECT_LE(atStart.jobs[1].prefetchEnd, atStart.jobs[0].start);
  // The mark moves when the next input is issued, not what the jobs do.
  EXPECT_EQ(marked.jobs[0].computeCycles, atStart.jobs[0].computeCycles);
  EXPECT_EQ(marked.jobs[1].computeCycles, atStart.jobs[1].computeCycles);
}

TEST(Timing, SeventeenthCommandStallsUntilAQueueEntryFrees) {
  std::vector<TraceOp> ops;
  for (int i = 0; i < 20; ++i) ops.push_back(get(kBase + 128 * i, 128));
  ops.push_back(wait(1));
  const Timeline full = simulate({job(ops)}, spus(1));
  EXPECT_GT(full.jobs[0].queueStallCycles, 320.0);
  EXPECT_GT(full.spus[0].queueStallCycles, 0.0);
  TimingConfig deep = spus(1);
  deep.queueDepth = 32;
  const Timeline roomy = simulate({job(ops)}, deep);
  EXPECT_EQ(roomy.jobs[0].queueStallCycles, 0.0);
  EXPECT_LT(roomy.frameCycles, full.frameCycles);
}

TEST(Timing, ListElementsAreStaggeredByTheirOverhead) {
  DmaCommandOp list{DmaKind::GetList, 0, 0x8000, kBase, 64 * 128, {}, "gather"};
  for (std::uint32_t i = 0; i < 64; ++i)
    list.elements.push_back({kBase + 1024 * i, 0x8000 + 128 * i, 128});
  TimingConfig config = spus(1);
  config.listElementOverheadCycles = 32;
  const Timeline t = simulate({job({TraceOp{JobPhase::Body, list}, wait(1)})}, config);
  EXPECT_NEAR(t.jobs[0].dmaWaitCycles, 320 + 63 * 32 + 128 / kBytesPerCycle, 1e-6);
  EXPECT_EQ(t.transfers[0].elements, 64u);
}

TEST(Timing, UnwaitedPutIsDrainedBeforeTheFrameEnds) {
  const Timeline t = simulate({job({compute(100), put(kBase, 16384)})}, spus(1));
  EXPECT_DOUBLE_EQ(t.jobs[0].end, 600 + 100);
  EXPECT_DOUBLE_EQ(t.frameCycles, 600 + 100 + 320 + 2048);
  EXPECT_DOUBLE_EQ(t.spus[0].dmaWaitCycles, 320 + 2048);  // the put is issued after the compute
}

TEST(Timing, JobsGoToTheSpuThatAsksFirst) {
  std::vector<JobTrace> jobs;
  for (int i = 0; i < 7; ++i)
    jobs.push_back(job({compute(i == 1 ? 50000 : 10000)}, "tile " + std::to_string(i)));
  const Timeline t = simulate(jobs, spus(3));
  // Ties go to the lower SPU index; SPU 1 is held up by job 1, so job 4 goes to SPU 0.
  EXPECT_EQ(t.jobs[0].spu, 0u);
  EXPECT_EQ(t.jobs[1].spu, 1u);
  EXPECT_EQ(t.jobs[2].spu, 2u);
  EXPECT_EQ(t.jobs[3].spu, 0u);
  EXPECT_EQ(t.jobs[4].spu, 1u);  // double buffering: SPU 1 fetched job 4 before job 1's body
  EXPECT_EQ(t.jobs[5].spu, 2u);
  EXPECT_EQ(t.jobs[6].spu, 0u);
  for (const SpuTiming& spu : t.spus)
    EXPECT_NEAR(spu.busyCycles + spu.idleCycles, t.frameCycles, 1e-6);
  EXPECT_EQ(t.spus[0].jobs + t.spus[1].jobs + t.spus[2].jobs, 7u);
}

TEST(Timing, SameTracesGiveIdenticalTimelines) {
  std::vector<JobTrace> jobs = doubleBufferedJobs();
  for (int i = 0; i < 30; ++i) {
    jobs.push_back(
        job({prefetchGet(kBase + 512 * i + 16, 3000 / 16 * 16), get(kBase + 128 * i, 16, 3),
             wait(9), compute(777 * (i % 5)), put(kBase, 2048), wait(2)}));
  }
  const Timeline first = simulate(jobs);
  const Timeline second = simulate(jobs);
  EXPECT_EQ(chromeTrace(first).dump(), chromeTrace(second).dump());
  EXPECT_EQ(first.frameCycles, second.frameCycles);
}

TEST(Timing, MalformedTracesAndConfigsAreRefused) {
  EXPECT_THROW(simulate({job({get(kBase, 128), prefetchGet(kBase, 128)})}), std::invalid_argument);
  EXPECT_THROW(simulate({job({TraceOp{JobPhase::PrefetchableInput, WaitTagsOp{1}}})}),
               std::invalid_argument);
  TimingConfig none;
  none.spuCount = 0;
  EXPECT_THROW(simulate({}, none), std::invalid_argument);
}

TEST(Timing, NoJobsIsAnEmptyFrame) {
  const Timeline t = simulate({});
  EXPECT_TRUE(t.jobs.empty());
  EXPECT_DOUBLE_EQ(t.frameCycles, 300);  // every SPU asked once
  EXPECT_EQ(t.utilisation(), 0.0);
}

TEST(Timing, ReplaysWhatTheMfcRecorded) {
  MainMemory memory;
  LocalStore ls;
  Mfc mfc(ls, memory);
  const Ea gbuffer = memory.allocate("gbuffer", 64 * kKiB);
  const Ea ao = memory.allocate("ao", 16 * kKiB);
  std::vector<JobTrace> traces;
  for (int tile = 0; tile < 8; ++tile) {
    mfc.beginJob("tile " + std::to_string(tile));
    const LsBuffer in = ls.allocate("in", 8192, 128);
    const LsBuffer out = ls.allocate("out", 2048, 128);
    {
      Mfc::PrefetchableInput prefetch(mfc);
      mfc.get(in, 0, gbuffer + 8192 * tile, 8192, 0, "gbuffer");
    }
    mfc.waitTags(1u << 0);
    mfc.recordCompute(5000, "shade");
    mfc.put(out, 0, ao + 2048 * tile, 2048, 1, "ao");
    mfc.waitTags(1u << 1);
    traces.push_back(mfc.endJob());
  }
  const Timeline t = simulate(traces, spus(2));
  EXPECT_EQ(t.jobs.size(), 8u);
  for (const JobTiming& j : t.jobs) {
    EXPECT_EQ(j.bytesIn, 8192u);
    EXPECT_EQ(j.bytesOut, 2048u);
    EXPECT_DOUBLE_EQ(j.computeCycles, 5000);
  }
  EXPECT_GT(t.utilisation(), 0.5);
  EXPECT_FALSE(t.summary().empty());
}

}  // namespace
}  // namespace aof::spu
