#include "spu_sim/trace_json.h"

#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "spu_sim/timing.h"

namespace aof::spu {
namespace {

Timeline smallFrame() {
  constexpr Ea base = MainMemory::kFirstRegionEa;
  std::vector<JobTrace> jobs;
  for (int i = 0; i < 6; ++i) {
    JobTrace trace{"tile " + std::to_string(i), {}, {}, 0, 0};
    for (int k = 0; k < 3; ++k) {
      const Ea ea = base + 16384 * (3 * i + k);
      trace.ops.push_back(
          {JobPhase::PrefetchableInput,
           DmaCommandOp{DmaKind::Get, 0, 0x8000, ea, 16384, {{ea, 0x8000, 16384}}, "gbuffer"}});
    }
    trace.ops.push_back({JobPhase::Body, WaitTagsOp{1}});
    trace.ops.push_back({JobPhase::Body, ComputeOp{4000, "shade"}});
    trace.ops.push_back(
        {JobPhase::Body,
         DmaCommandOp{DmaKind::Put, 1, 0x8000, base, 4096, {{base, 0x8000, 4096}}, "ao"}});
    trace.ops.push_back({JobPhase::Body, WaitTagsOp{2}});
    jobs.push_back(std::move(trace));
  }
  TimingConfig config;
  config.spuCount = 2;
  return simulate(jobs, config);
}

TEST(ChromeTrace, NamesTracksAndNestsSlices) {
  const Timeline timeline = smallFrame();
  const nlohmann::json trace = chromeTrace(timeline);
  EXPECT_EQ(trace["displayTimeUnit"], "ns");
  ASSERT_TRUE(trace["traceEvents"].is_array());

  std::map<int, std::string> trackNames;
  std::map<int, std::vector<std::pair<double, double>>> slices;
  int jobSlices = 0;
  int dmaSlices = 0;
  for (const auto& event : trace["traceEvents"]) {
    if (event["ph"] == "M" && event["name"] == "thread_name") {
      trackNames[event["tid"].get<int>()] = event["args"]["name"].get<std::string>();
    }
    if (event["ph"] == "X") {
      const double ts = event["ts"].get<double>();
      const double dur = event["dur"].get<double>();
      EXPECT_GE(dur, 0.0);
      slices[event["tid"].get<int>()].push_back({ts, ts + dur});
      if (event["cat"] == "job") ++jobSlices;
      if (event["cat"] == "dma") ++dmaSlices;
    }
  }
  std::set<std::string> names;
  for (const auto& [tid, name] : trackNames) names.insert(name);
  EXPECT_TRUE(names.count("SPU 0"));
  EXPECT_TRUE(names.count("SPU 1"));
  EXPECT_TRUE(names.count("SPU 0 DMA"));
  EXPECT_TRUE(names.count("SPU 1 DMA"));
  EXPECT_EQ(jobSlices, 6);
  EXPECT_EQ(dmaSlices, 6 * 4);

  // On every track, slices either nest or do not overlap (what the viewers require).
  constexpr double kSlack = 1e-9;
  for (auto& [tid, list] : slices) {
    EXPECT_TRUE(trackNames.count(tid)) << "unnamed track " << tid;
    std::vector<std::pair<double, double>> open;
    for (const auto& [start, end] : list) {
      while (!open.empty() && open.back().second <= start + kSlack) open.pop_back();
      if (!open.empty()) {
        EXPECT_LE(end, open.back().second + kSlack) << "track " << trackNames[tid];
      }
      open.push_back({start, end});
    }
  }

  // Timestamps are microseconds of simulated time.
  double last = 0;
  for (const auto& [tid, list] : slices) {
    for (const auto& [start, end] : list) last = std::max(last, end);
  }
  EXPECT_NEAR(last, timeline.frameCycles / 3.2e3, 1e-6);
}

TEST(ChromeTrace, WritesParseableJson) {
  std::ostringstream out;
  writeChromeTrace(smallFrame(), out);
  const nlohmann::json parsed = nlohmann::json::parse(out.str());
  EXPECT_TRUE(parsed.contains("traceEvents"));
}

}  // namespace
}  // namespace aof::spu
