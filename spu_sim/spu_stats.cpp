#include "spu_sim/spu_stats.h"

#include <algorithm>
#include <nlohmann/json.hpp>

namespace aof::spu {

SpuFrameStats frameStats(const std::vector<JobTrace>& traces,
                         const std::vector<TileJobSummary>& summaries, const Timeline& timeline) {
  SpuFrameStats s;
  s.spus = timeline.spuCount;
  s.clockHz = timeline.clockHz;
  s.frameCycles = timeline.frameCycles;
  s.frameMs = timeline.frameMs();
  s.utilisation = timeline.utilisation();
  s.dmaWaitShare = timeline.dmaWaitShare();
  s.perSpu = timeline.spus;
  for (std::size_t j = 0; j < traces.size(); ++j) {
    const JobTrace& trace = traces[j];
    const JobTiming& timing = timeline.jobs[j];
    SpuJobStats job;
    job.label = trace.label;
    job.tile = summaries[j];
    job.spu = timing.spu;
    job.lsHighWater = summaries[j].lsHighWater;
    job.dmaBytesIn = trace.stats.bytesIn;
    job.dmaBytesOut = trace.stats.bytesOut;
    job.dmaCommands = trace.stats.commands;
    job.dmaListElements = trace.stats.listElements;
    job.computeCycles = timing.computeCycles;
    job.dmaWaitCycles = timing.dmaWaitCycles;
    job.queueStallCycles = timing.queueStallCycles;
    for (const TraceOp& op : trace.ops)
      if (const auto* c = std::get_if<ComputeOp>(&op.op); c && c->label.ends_with(": evaluate"))
        job.evaluateCycles += static_cast<double>(c->cycles);
    job.start = timing.start;
    job.end = timing.end;
    s.jobs.push_back(std::move(job));
  }
  return s;
}

SpuFrameStats::Totals SpuFrameStats::totals() const {
  Totals t;
  for (const SpuJobStats& j : jobs) {
    ++t.jobs;
    t.tiles += j.tile.tiles;
    t.emptyTiles += j.tile.emptyTiles;
    t.tilesWithFields += j.tile.tilesWithFields;
    t.texturesReused += j.tile.texturesReused;
    t.recordsReused += j.tile.recordsReused;
    t.textureBytesReused += j.tile.textureBytesReused;
    t.fieldPieces += j.tile.texturePieces;
    t.streamedFields += j.tile.fieldsStreamed;
    t.dmaBytesIn += j.dmaBytesIn;
    t.dmaBytesOut += j.dmaBytesOut;
    t.textureBytes += j.tile.textureBytes;
    t.dmaCommands += j.dmaCommands;
    t.dmaListElements += j.dmaListElements;
    t.computeCycles += j.computeCycles;
    t.dmaWaitCycles += j.dmaWaitCycles;
    t.evaluateCycles += j.evaluateCycles;
    t.pixelFieldsEvaluated += j.tile.pixelFieldsEvaluated;
    t.tilesWithDecals += j.tile.tilesWithDecals;
    t.decalBlocksFetched += j.tile.decalBlocksFetched;
    t.decalBlockBytes += j.tile.decalBlockBytes;
    t.decalDmaBytes += j.tile.decalBlockBytes + j.tile.decalTableBytes;
    t.decalCycles += j.tile.decalCycles;
    t.decalPixelsEvaluated += j.tile.decalPixelsEvaluated;
    t.lsHighWater = std::max(t.lsHighWater, j.lsHighWater);
  }
  return t;
}

nlohmann::json toJson(const SpuFrameStats& s) {
  using nlohmann::json;
  const SpuFrameStats::Totals t = s.totals();
  json jobs = json::array();
  for (const SpuJobStats& j : s.jobs)
    jobs.push_back({{"label", j.label},
                    {"tile", {j.tile.x0, j.tile.y0, j.tile.width, j.tile.height}},
                    {"tiles", j.tile.tiles},
                    {"spu", j.spu},
                    {"empty", j.tile.empty},
                    {"fields_tested", j.tile.fieldsTested},
                    {"fields_survived", j.tile.fieldsSurvived},
                    {"fields_streamed", j.tile.fieldsStreamed},
                    {"texture_pieces", j.tile.texturePieces},
                    {"texture_bytes", j.tile.textureBytes},
                    {"textures_reused", j.tile.texturesReused},
                    {"texture_bytes_reused", j.tile.textureBytesReused},
                    {"records_reused", j.tile.recordsReused},
                    {"ls_high_water_bytes", j.lsHighWater},
                    {"dma_bytes_in", j.dmaBytesIn},
                    {"dma_bytes_out", j.dmaBytesOut},
                    {"dma_commands", j.dmaCommands},
                    {"dma_list_elements", j.dmaListElements},
                    {"compute_cycles", j.computeCycles},
                    {"evaluate_cycles", j.evaluateCycles},
                    {"pixel_fields_evaluated", j.tile.pixelFieldsEvaluated},
                    {"decals_survived", j.tile.decalsSurvived},
                    {"decals_applied", j.tile.decalsApplied},
                    {"decal_blocks_fetched", j.tile.decalBlocksFetched},
                    {"decal_block_bytes", j.tile.decalBlockBytes},
                    {"decal_dma_bytes", j.tile.decalBlockBytes + j.tile.decalTableBytes},
                    {"decal_cycles", j.tile.decalCycles},
                    {"decal_rectangle_pixels", j.tile.decalRectanglePixels},
                    {"decal_pixels_evaluated", j.tile.decalPixelsEvaluated},
                    {"dma_wait_cycles", j.dmaWaitCycles},
                    {"queue_stall_cycles", j.queueStallCycles},
                    {"start_cycle", j.start},
                    {"end_cycle", j.end}});
  json spus = json::array();
  for (std::size_t i = 0; i < s.perSpu.size(); ++i) {
    const SpuTiming& p = s.perSpu[i];
    spus.push_back({{"spu", i},
                    {"jobs", p.jobs},
                    {"compute_cycles", p.computeCycles},
                    {"dma_wait_cycles", p.dmaWaitCycles},
                    {"queue_stall_cycles", p.queueStallCycles},
                    {"atomic_cycles", p.atomicCycles},
                    {"idle_cycles", p.idleCycles}});
  }
  return {{"engine", "spu"},
          {"spus", s.spus},
          {"tile", s.tile},
          {"job_tiles", {s.jobTilesX, s.jobTilesY}},
          {"image", {s.width, s.height}},
          {"ls_kib", s.lsBytes / 1024},
          {"reserve_kib", s.reserveBytes / 1024},
          {"clock_ghz", s.clockHz / 1e9},
          {"fields_loaded", s.fieldsLoaded},
          {"fields_in_table", s.fieldsInTable},
          {"cycles", s.countedEveryJob ? "counted per job" : "per-loop model"},
          {"normals", s.normalsPrefetched ? "prefetched" : "on demand"},
          {"frame_cycles", s.frameCycles},
          {"frame_ms", s.frameMs},
          {"utilisation", s.utilisation},
          {"dma_wait_share", s.dmaWaitShare},
          {"totals",
           {{"jobs", t.jobs},
            {"tiles", t.tiles},
            {"empty_tiles", t.emptyTiles},
            {"tiles_with_fields", t.tilesWithFields},
            {"field_pieces", t.fieldPieces},
            {"streamed_fields", t.streamedFields},
            {"dma_bytes_in", t.dmaBytesIn},
            {"dma_bytes_out", t.dmaBytesOut},
            {"texture_bytes", t.textureBytes},
            {"textures_reused", t.texturesReused},
            {"texture_bytes_reused", t.textureBytesReused},
            {"records_reused", t.recordsReused},
            {"dma_commands", t.dmaCommands},
            {"dma_list_elements", t.dmaListElements},
            {"compute_cycles", t.computeCycles},
            {"dma_wait_cycles", t.dmaWaitCycles},
            {"evaluate_cycles", t.evaluateCycles},
            {"pixel_fields_evaluated", t.pixelFieldsEvaluated},
            {"tiles_with_decals", t.tilesWithDecals},
            {"decal_blocks_fetched", t.decalBlocksFetched},
            {"decal_block_bytes", t.decalBlockBytes},
            {"decal_dma_bytes", t.decalDmaBytes},
            {"decal_cycles", t.decalCycles},
            {"decal_pixels_evaluated", t.decalPixelsEvaluated},
            {"ls_high_water_bytes", t.lsHighWater}}},
          {"per_spu", spus},
          {"jobs", jobs}};
}

}  // namespace aof::spu
