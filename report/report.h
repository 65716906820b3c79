// `aofield report`: sweeps what matters for the scene (field resolution, cubemap size,
// occlusion model, RGBA8 vs float fields, normal offset, boundary treatment, every engine)
// on its cameras, measures each point's bake time, apply time, bytes and error against
// ray-traced truth, and writes report.md, results.csv, plots and images.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "apply/engine.h"
#include "base/scene.h"
#include "gl/context.h"

namespace aof::report {

// An engine the report can time: created per apply with the context when it needs one.
struct EngineFactory {
  std::string name;
  std::function<std::unique_ptr<apply::Engine>(gl::Context&)> make;
  // For an engine that simulates a target machine: the simulated frame time in ms of its
  // last run() (the spu engine's PS3 milliseconds); empty for engines timed only on the host.
  std::function<double(const apply::Engine&)> simulatedMs;
};

struct ReportOptions {
  std::filesystem::path outDir;
  glm::ivec2 size{480, 270};
  int rays = 256;
  bool quick = false;  // one bake configuration, for smoke checks
  gl::Backend backend = gl::Backend::Auto;
  std::vector<EngineFactory> engines;  // reference and gl are always measured
};

void writeReport(const Scene& scene, const ReportOptions& options);

}  // namespace aof::report
