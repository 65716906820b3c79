#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/gbuffer.h"
#include "base/scene.h"
#include "cmd/commands.h"
#include "measure/truth.h"

namespace aof::cmd {

namespace {
struct TruthArgs {
  std::string scene;
  std::string gbuffer;
  std::string out;
  std::string png;
  long long rays = 256;
  std::string occluders = "baked";
  std::vector<std::string> objects;
  uint64_t seed = 1;
  int threads = 0;
};
}  // namespace

Action addTruthCommand(CLI::App& app) {
  auto args = std::make_shared<TruthArgs>();
  CLI::App* c =
      app.add_subcommand("truth", "Ray-trace the ground-truth AO of a G-buffer (docs/truth.md)");
  c->add_option("scene", args->scene,
                "glTF 2.0 scene (.gltf or .glb) the G-buffer was rendered from")
      ->required();
  c->add_option("--gbuffer", args->gbuffer, "G-buffer EXR (aofield gbuffer)")->required();
  c->add_option("-o,--output", args->out, "Output AO image (EXR: AO, valid, AOStdErr)")->required();
  c->add_option("--rays", args->rays, "Cosine-weighted rays per pixel, 1..1000000")
      ->capture_default_str();
  c->add_option(
       "--occluders", args->occluders,
       "baked: the extras.aofield / extras.aodecal nodes and their subtrees; all: every mesh")
      ->capture_default_str();
  c->add_option("--object", args->objects,
                "With --occluders baked: the baked nodes (by name), as given to aofield bake "
                "--object; repeatable");
  c->add_option("--seed", args->seed, "Seed of the per-pixel sample randomisation")
      ->capture_default_str();
  c->add_option("--threads", args->threads, "Worker threads, 0 = all cores")->capture_default_str();
  c->add_option("--png", args->png, "Also write the AO as an 8-bit grey PNG");
  return [args]() {
    measure::TruthOptions o;
    if (args->rays < 1 || args->rays > 1'000'000)
      throw Error("--rays " + std::to_string(args->rays) + ": must be between 1 and 1000000");
    o.rays = static_cast<int>(args->rays);
    if (args->occluders == "baked")
      o.occluders = measure::TruthOptions::Occluders::Baked;
    else if (args->occluders == "all")
      o.occluders = measure::TruthOptions::Occluders::All;
    else
      throw Error("--occluders '" + args->occluders + "': expected baked or all");
    if (!args->objects.empty() && o.occluders != measure::TruthOptions::Occluders::Baked)
      throw Error("--object names the baked occluders; it does not go with --occluders all");
    o.objects = args->objects;
    if (args->threads < 0 || args->threads > 1024)
      throw Error("--threads must be between 0 and 1024");
    o.threads = args->threads;
    o.seed = args->seed;
    // Checked before the trace; written together after it.
    OutputFiles outputs;
    outputs.addInput(args->scene, "the scene");
    outputs.addInput(args->gbuffer, "--gbuffer");
    const std::filesystem::path& aoPath = outputs.add(args->out, "--output");
    const std::filesystem::path* pngPath =
        args->png.empty() ? nullptr : &outputs.add(args->png, "--png");

    const Scene scene = Scene::load(args->scene);
    measure::checkObjectsNamed(scene, o);
    const GBuffer gbuffer = GBuffer::read(args->gbuffer);
    if (gbuffer.sceneHash != scene.contentHash())
      std::fprintf(stderr,
                   "aofield truth: warning: %s was rendered from %s, not from %s (sha256 %s)\n",
                   args->gbuffer.c_str(),
                   gbuffer.sceneHash.empty() ? "an unrecorded scene" : gbuffer.sceneHash.c_str(),
                   args->scene.c_str(), scene.contentHash().c_str());

    if (measure::bakedOccludersUndeclared(scene, o))
      std::fprintf(stderr,
                   "aofield truth: %s: no node carries extras.aofield or extras.aodecal and no "
                   "--object was given; "
                   "every mesh occludes (as --occluders all)\n",
                   args->scene.c_str());

    const auto start = std::chrono::steady_clock::now();
    const AoImage truth = measure::computeTruth(scene, gbuffer, o);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    outputs.write(aoPath, [&](const auto& p) { truth.write(p); });
    if (pngPath) outputs.write(*pngPath, [&](const auto& p) { truth.writePng(p); });
    outputs.commit();

    size_t traced = 0;
    double sumAo = 0.0, sumStdErr = 0.0;
    for (size_t i = 0; i < truth.ao.size(); ++i)
      if (truth.valid[i] > 0.5f) {
        ++traced;
        sumAo += truth.ao[i];
        sumStdErr += truth.stdErr[i];
      }
    const double rays = static_cast<double>(traced) * static_cast<double>(o.rays);
    const double n = traced > 0 ? static_cast<double>(traced) : 1.0;
    std::printf(
        "traced %zu pixels x %d rays in %.2f s (%.2f M rays/s): mean AO %.4f, mean std err %.4f -> "
        "%s\n",
        traced, o.rays, seconds, seconds > 0 ? rays / seconds * 1e-6 : 0.0, sumAo / n,
        sumStdErr / n, args->out.c_str());
    return 0;
  };
}

}  // namespace aof::cmd
