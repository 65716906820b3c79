#include <algorithm>
#include <chrono>
#include <cstdio>

#include "apply/engine.h"
#include "base/error.h"
#include "base/gbuffer.h"
#include "base/scene.h"
#include "cmd/commands.h"
#include "gl/context.h"

namespace aof::cmd {

Action addApplyCommand(CLI::App& app) {
  struct Args {
    std::string scene, gbuffer, fields, out, png, engine = "reference", model = "cap", scope = "self",
        format = "rgba8", gl = "auto";
    double normalOffset = 0.5;
    int bench = 0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* c = app.add_subcommand("apply", "Apply baked AO fields to a G-buffer");
  c->add_option("scene", a->scene, "glTF 2.0 scene that places the fields")->required();
  c->add_option("--gbuffer", a->gbuffer, "G-buffer EXR from aofield gbuffer")->required();
  c->add_option("--fields", a->fields, "Directory written by aofield bake")->required();
  c->add_option("-o,--output", a->out, "Output AO EXR (channel AO, 1 = unoccluded)")->required();
  c->add_option("--png", a->png, "Also write an 8-bit PNG");
  c->add_option("--engine", a->engine, "reference or gl")->capture_default_str();
  c->add_option("--model", a->model, "Occlusion model: cone or cap")->capture_default_str();
  c->add_option("--normal-offset", a->normalOffset, "Lookup offset along the normal, in voxels")->capture_default_str();
  c->add_option("--offset-scope", a->scope, "Offset pixels of the field's own object (self) or all")->capture_default_str();
  c->add_option("--field-format", a->format, "rgba8 (runtime .aofield) or float (.aofield.exr)")->capture_default_str();
  c->add_option("--gl", a->gl, "GL backend for --engine gl: auto, egl or osmesa")->capture_default_str();
  c->add_option("--bench", a->bench, "Run the apply N times after a warm-up and print its timing");
  return [a]() {
    apply::ApplySettings s;
    auto model = apply::parseModel(a->model);
    if (!model) throw Error("--model '" + a->model + "': expected cone or cap");
    s.model = *model;
    auto scope = apply::parseOffsetScope(a->scope);
    if (!scope) throw Error("--offset-scope '" + a->scope + "': expected self or all");
    s.offsetScope = *scope;
    auto format = apply::parseFieldFormat(a->format);
    if (!format) throw Error("--field-format '" + a->format + "': expected rgba8 or float");
    s.format = *format;
    if (!std::isfinite(a->normalOffset) || std::abs(a->normalOffset) > 16)
      throw Error("--normal-offset must be a finite number of voxels in [-16, 16]");
    s.normalOffset = a->normalOffset;
    if (a->bench < 0 || a->bench > 100000) throw Error("--bench must be between 0 and 100000");
    if (a->engine != "reference" && a->engine != "gl") throw Error("--engine '" + a->engine + "': expected reference or gl");
    auto backend = gl::parseBackend(a->gl);
    if (!backend) throw Error("--gl '" + a->gl + "': expected auto, egl or osmesa");

    const Scene scene = Scene::load(a->scene);
    const GBuffer g = GBuffer::read(a->gbuffer);
    const apply::FieldSet fields = apply::loadFieldSet(scene, a->fields, s.format);
    if (!g.sceneHash.empty() && g.sceneHash != scene.contentHash())
      std::fprintf(stderr, "aofield apply: warning: %s was rendered from another scene than %s\n", a->gbuffer.c_str(),
                   a->scene.c_str());

    std::unique_ptr<gl::Context> ctx;
    std::unique_ptr<apply::Engine> engine;
    if (a->engine == "gl") {
      ctx = gl::createContext(*backend);
      engine = apply::makeGlEngine(*ctx);
    } else {
      engine = apply::makeReferenceEngine();
    }
    engine->prepare(g, fields, s);
    AoImage ao = engine->run();
    if (a->bench > 0) {
      std::vector<double> ms;
      for (int i = 0; i < a->bench; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        ao = engine->run();
        ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      }
      std::vector<double> sorted = ms;
      std::sort(sorted.begin(), sorted.end());
      const double median = sorted.size() % 2 ? sorted[sorted.size() / 2]
                                              : 0.5 * (sorted[sorted.size() / 2 - 1] + sorted[sorted.size() / 2]);
      std::printf("apply ms: median %.3f min %.3f max %.3f\n", median, sorted.front(), sorted.back());
    }
    ao.write(a->out);
    if (!a->png.empty()) ao.writePng(a->png);
    return 0;
  };
}

}  // namespace aof::cmd
