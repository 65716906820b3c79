#include <cstdio>

#include "base/camera.h"
#include "base/error.h"
#include "base/scene.h"
#include "cmd/commands.h"
#include "report/report.h"
#include "spu_sim/spu_engine.h"

namespace aof::cmd {

Action addReportCommand(CLI::App& app) {
  struct Args {
    std::string scene, out, size = "480x270", gl = "auto";
    int rays = 256;
    bool quick = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* c = app.add_subcommand(
      "report", "Sweep bake and apply settings and report error against run time");
  c->add_option("scene", a->scene, "glTF 2.0 scene with extras.aofield nodes")->required();
  c->add_option("-o,--output", a->out, "Report directory (report.md, results.csv, PNGs)")
      ->required();
  c->add_option("--size", a->size, "Image size for every camera")->capture_default_str();
  c->add_option("--rays", a->rays, "Truth rays per pixel")->capture_default_str();
  c->add_option("--gl", a->gl, "GL backend: auto, egl or osmesa")->capture_default_str();
  c->add_flag(
      "--quick", a->quick,
      "Three small bakes (cube 16: raster fade and max, raycast) and one camera (smoke checks)");
  return [a]() {
    report::ReportOptions o;
    o.outDir = a->out;
    const glm::ivec2 size = parseImageSize(a->size);
    o.size = size;
    if (a->rays < 1 || a->rays > 65536) throw Error("--rays must be between 1 and 65536");
    o.rays = a->rays;
    o.quick = a->quick;
    auto backend = gl::parseBackend(a->gl);
    if (!backend) throw Error("--gl '" + a->gl + "': expected auto, egl or osmesa");
    o.backend = *backend;
    // The spu engine at its defaults (6 SPUs, 64-pixel tiles): PS3 ms next to host ms.
    o.engines.push_back(
        {"spu", [](gl::Context&) -> std::unique_ptr<apply::Engine> { return spu::makeSpuEngine(); },
         [](const apply::Engine& e) {
           return static_cast<const spu::SpuEngine&>(e).stats().frameMs;
         }});
    const Scene scene = Scene::load(a->scene);
    report::writeReport(scene, o);
    std::printf(
        "report written to %s (report.md, results.csv, error_vs_bake_time.png, "
        "error_vs_apply_time.png, "
        "ao.png, truth.png, error.png)\n",
        a->out.c_str());
    return 0;
  };
}

}  // namespace aof::cmd
