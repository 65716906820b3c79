#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "apply/engine.h"
#include "base/atomic_file.h"
#include "base/error.h"
#include "base/gbuffer.h"
#include "base/manifest.h"
#include "base/scene.h"
#include "cmd/commands.h"
#include "gl/context.h"
#include "spu_sim/spu_engine.h"
#include "spu_sim/trace_json.h"

namespace aof::cmd {

Action addApplyCommand(CLI::App& app) {
  struct Args {
    std::string scene, gbuffer, fields, out, png, engine = "reference", model = "cap",
                                                  scope = "self", format = "rgba8", gl = "auto",
                                                  decalSelf = "skip";
    double normalOffset = 0.5;
    int bench = 0;
    int spus = 6, tile = 64, lsKib = 256;
    std::string jobTiles = "1x1";
    std::string trace, stats;
    bool countCycles = false, normalsOnDemand = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* c = app.add_subcommand("apply", "Apply baked AO fields and decals to a G-buffer");
  c->add_option("scene", a->scene, "glTF 2.0 scene that places the fields")->required();
  c->add_option("--gbuffer", a->gbuffer, "G-buffer EXR from aofield gbuffer")->required();
  c->add_option("--fields", a->fields, "Directory written by aofield bake")->required();
  c->add_option("-o,--output", a->out, "Output AO EXR (channel AO, 1 = unoccluded)")->required();
  c->add_option("--png", a->png, "Also write an 8-bit PNG");
  c->add_option("--engine", a->engine, "reference, gl or spu (simulated PS3 SPUs)")
      ->capture_default_str();
  c->add_option("--model", a->model, "Occlusion model: cone or cap")->capture_default_str();
  c->add_option("--normal-offset", a->normalOffset, "Lookup offset along the normal, in voxels")
      ->capture_default_str();
  c->add_option("--offset-scope", a->scope, "Offset pixels of the field's own object (self) or all")
      ->capture_default_str();
  c->add_option("--field-format", a->format, "rgba8 (runtime .aofield) or float (.aofield.exr)")
      ->capture_default_str();
  c->add_option("--gl", a->gl, "GL backend for --engine gl: auto, egl or osmesa")
      ->capture_default_str();
  c->add_option("--decal-self", a->decalSelf,
                "A decal on its own object's pixels: skip or apply (docs/decals.md)")
      ->capture_default_str();
  c->add_option("--bench", a->bench, "Run the apply N times after a warm-up and print its timing");
  // --engine spu (docs/spu-engine.md).
  std::vector<CLI::Option*> spuOptions = {
      c->add_option("--spus", a->spus, "spu: simulated SPUs taking tile jobs (1..64)")
          ->capture_default_str(),
      c->add_option("--tile", a->tile, "spu: tile size in pixels (a multiple of 4 in 8..256)")
          ->capture_default_str(),
      c->add_option("--job-tiles", a->jobTiles,
                    "spu: tiles per job, WxH or N (= Nx1), each 1..16; a job fetches a field "
                    "once for all its tiles")
          ->capture_default_str(),
      c->add_option("--ls-kib", a->lsKib,
                    "spu: local store per SPU in KiB (32 of it are code and stack)")
          ->capture_default_str(),
      c->add_option("--trace", a->trace,
                    "spu: write the frame's simulated timeline (Chrome trace JSON)"),
      c->add_option("--stats", a->stats, "spu: write per-job and frame statistics (JSON)"),
      c->add_flag("--count-cycles", a->countCycles,
                  "spu: count every job's cycles instead of the per-loop model"),
      c->add_flag("--normals-on-demand", a->normalsOnDemand,
                  "spu: fetch normals and object ids only for tiles a field survives in, not with "
                  "the depth")};
  return [a, spuOptions]() {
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
    if (a->decalSelf != "skip" && a->decalSelf != "apply")
      throw Error("--decal-self '" + a->decalSelf + "': expected skip or apply");
    s.decalOnSelf = a->decalSelf == "apply";
    if (a->bench < 0 || a->bench > 100000) throw Error("--bench must be between 0 and 100000");
    if (a->engine != "reference" && a->engine != "gl" && a->engine != "spu")
      throw Error("--engine '" + a->engine + "': expected reference, gl or spu");
    spu::SpuEngineOptions spuOptionValues;
    if (a->engine == "spu") {
      if (s.format != apply::FieldFormat::Rgba8)
        throw Error(
            "--engine spu applies only --field-format rgba8: the SPU jobs DMA the runtime .aofield "
            "RGBA8 textures");
      if (a->spus < 1 || a->spus > 64)
        throw Error("--spus must be between 1 and 64, got " + std::to_string(a->spus));
      if (a->tile < 8 || a->tile > 256 || a->tile % 4 != 0)
        throw Error("--tile must be a multiple of 4 between 8 and 256, got " +
                    std::to_string(a->tile));
      if (a->lsKib <= 32 || a->lsKib > 65536)
        throw Error(
            "--ls-kib must be above the 32 KiB code-and-stack reserve and at most 65536, got " +
            std::to_string(a->lsKib));
      {
        // N or WxH, each 1..16.
        auto count = [](std::string_view text) -> std::uint32_t {
          if (text.empty() || text.size() > 2 ||
              text.find_first_not_of("0123456789") != std::string_view::npos)
            return 0;
          const std::uint32_t n = static_cast<std::uint32_t>(std::stoul(std::string(text)));
          return n <= 16 ? n : 0;
        };
        const std::string_view text = a->jobTiles;
        const std::size_t x = text.find('x');
        const std::uint32_t w = count(text.substr(0, x));
        const std::uint32_t h = x == std::string_view::npos ? 1 : count(text.substr(x + 1));
        if (w == 0 || h == 0)
          throw Error("--job-tiles '" + a->jobTiles +
                      "': expected WxH or N with each in 1..16 (tiles per job)");
        spuOptionValues.jobTilesX = w;
        spuOptionValues.jobTilesY = h;
      }
      spuOptionValues.spus = static_cast<uint32_t>(a->spus);
      spuOptionValues.tile = static_cast<uint32_t>(a->tile);
      spuOptionValues.lsKib = static_cast<uint32_t>(a->lsKib);
      spuOptionValues.countCycles = a->countCycles;
      spuOptionValues.prefetchNormals = !a->normalsOnDemand;
    } else {
      for (const CLI::Option* o : spuOptions)
        if (o->count() > 0) throw Error(o->get_name() + " applies only to --engine spu");
    }
    auto backend = gl::parseBackend(a->gl);
    if (!backend) throw Error("--gl '" + a->gl + "': expected auto, egl or osmesa");
    // Every output is checked before the apply and appears with the others after it, or none.
    OutputFiles outputs;
    outputs.addInput(a->scene, "the scene");
    outputs.addInput(a->gbuffer, "--gbuffer");
    // The bake's manifest and the files it lists (a broken manifest is reported by the load).
    const std::filesystem::path manifest = std::filesystem::path(a->fields) / "manifest.json";
    outputs.addInput(manifest, "--fields");
    try {
      for (const ManifestEntry& e : Manifest::read(manifest).entries)
        for (const auto& [role, name] : e.files)
          outputs.addInput(std::filesystem::path(a->fields) / name, "--fields");
    } catch (const Error&) {
      // Not readable here: loadFieldSet below reports why, before anything is written.
    }
    const std::filesystem::path& aoPath = outputs.add(a->out, "--output");
    const std::filesystem::path* pngPath = a->png.empty() ? nullptr : &outputs.add(a->png, "--png");
    const std::filesystem::path* tracePath =
        a->trace.empty() ? nullptr : &outputs.add(a->trace, "--trace");
    const std::filesystem::path* statsPath =
        a->stats.empty() ? nullptr : &outputs.add(a->stats, "--stats");

    const Scene scene = Scene::load(a->scene);
    const GBuffer g = GBuffer::read(a->gbuffer);
    const apply::FieldSet fields = apply::loadFieldSet(scene, a->fields, s.format);
    if (!g.sceneHash.empty() && g.sceneHash != scene.contentHash())
      std::fprintf(stderr, "aofield apply: warning: %s was rendered from another scene than %s\n",
                   a->gbuffer.c_str(), a->scene.c_str());

    std::unique_ptr<gl::Context> ctx;
    std::unique_ptr<apply::Engine> engine;
    spu::SpuEngine* spuEngine = nullptr;
    if (a->engine == "gl") {
      ctx = gl::createContext(*backend);
      engine = apply::makeGlEngine(*ctx);
    } else if (a->engine == "spu") {
      auto e = spu::makeSpuEngine(spuOptionValues);
      spuEngine = e.get();
      engine = std::move(e);
    } else {
      engine = apply::makeReferenceEngine();
    }
    engine->prepare(g, fields, s);
    const auto applyStart = std::chrono::steady_clock::now();
    AoImage ao = engine->run();
    const double applyMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - applyStart)
            .count();
    if (a->bench > 0) {
      std::vector<double> ms;
      for (int i = 0; i < a->bench; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        engine->run(ao);
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
      }
      std::vector<double> sorted = ms;
      std::sort(sorted.begin(), sorted.end());
      const double median = sorted.size() % 2
                                ? sorted[sorted.size() / 2]
                                : 0.5 * (sorted[sorted.size() / 2 - 1] + sorted[sorted.size() / 2]);
      std::printf("apply ms: median %.3f min %.3f max %.3f\n", median, sorted.front(),
                  sorted.back());
    }
    outputs.write(aoPath, [&](const auto& p) { ao.write(p); });
    if (pngPath) outputs.write(*pngPath, [&](const auto& p) { ao.writePng(p); });
    if (spuEngine) {
      if (tracePath)
        outputs.write(*tracePath, [&](const auto& p) {
          writeFileAtomically(p, spu::chromeTrace(spuEngine->timeline()).dump());
        });
      if (statsPath)
        outputs.write(*statsPath, [&](const auto& p) {
          writeFileAtomically(p, spu::toJson(spuEngine->stats()).dump(2) + "\n");
        });
    }
    outputs.commit();
    if (spuEngine) {
      // With --bench, stdout holds the one `apply ms` line (the contract's), so that scripts
      // read it alone; the frame's summary goes to stderr then.
      const spu::SpuFrameStats& st = spuEngine->stats();
      std::fprintf(a->bench > 0 ? stderr : stdout,
                   "spu: frame %.3f ms simulated on %u SPUs at %.1f GHz, utilisation %.1f%%, DMA "
                   "wait %.1f%%, host apply %.1f ms\n",
                   st.frameMs, st.spus, st.clockHz / 1e9, 100 * st.utilisation,
                   100 * st.dmaWaitShare, applyMs);
    }
    return 0;
  };
}

}  // namespace aof::cmd
