// What a frame on the simulated SPUs did and how long it took: per job and in total.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "spu_sim/job_trace.h"
#include "spu_sim/tile_job.h"
#include "spu_sim/timeline.h"

namespace aof::spu {

struct SpuJobStats {
  std::string label;
  TileJobSummary tile;
  std::uint32_t spu = 0;
  std::uint32_t lsHighWater = 0;  // bytes, reserve and double buffers included
  std::uint64_t dmaBytesIn = 0, dmaBytesOut = 0;
  std::uint32_t dmaCommands = 0, dmaListElements = 0;
  double computeCycles = 0, dmaWaitCycles = 0, queueStallCycles = 0;
  double evaluateCycles = 0;  // of the compute, in the evaluate passes
  double start = 0, end = 0;  // of the job's body, in cycles from the frame's start
};

struct SpuFrameStats {
  std::uint32_t spus = 0, tile = 0, width = 0, height = 0;
  std::uint32_t jobTilesX = 1, jobTilesY = 1;
  std::uint32_t lsBytes = 0, reserveBytes = 0;
  double clockHz = 0;
  std::uint32_t fieldsLoaded = 0, fieldsInTable = 0;
  bool countedEveryJob = false;  // cycles counted per job (true) or from the per-loop model
  bool normalsPrefetched = true;
  double frameCycles = 0, frameMs = 0, utilisation = 0, dmaWaitShare = 0;
  std::vector<SpuJobStats> jobs;
  std::vector<SpuTiming> perSpu;

  struct Totals {
    std::uint32_t jobs = 0, tiles = 0, emptyTiles = 0, tilesWithFields = 0;
    std::uint32_t fieldPieces = 0, streamedFields = 0;
    std::uint64_t dmaBytesIn = 0, dmaBytesOut = 0, textureBytes = 0;
    // Whole textures and records that a later tile of a job used again instead of fetching.
    std::uint32_t texturesReused = 0, recordsReused = 0;
    std::uint64_t textureBytesReused = 0;
    std::uint32_t dmaCommands = 0, dmaListElements = 0;
    double computeCycles = 0, dmaWaitCycles = 0;
    double evaluateCycles = 0;
    std::uint64_t pixelFieldsEvaluated = 0;
    // Decals (decal_pass.h): tiles where one was applied, blocks and bytes moved for them
    // (DXT5 blocks, and the cull table and records), compute of the decal passes.
    std::uint32_t tilesWithDecals = 0;
    std::uint64_t decalBlocksFetched = 0, decalBlockBytes = 0, decalDmaBytes = 0;
    std::uint64_t decalCycles = 0, decalPixelsEvaluated = 0;
    std::uint32_t lsHighWater = 0;  // the largest of the jobs'
  };
  Totals totals() const;
};

SpuFrameStats frameStats(const std::vector<JobTrace>& traces,
                         const std::vector<TileJobSummary>& summaries, const Timeline& timeline);

nlohmann::json toJson(const SpuFrameStats& stats);

}  // namespace aof::spu
