#include <cstdio>
#include <iostream>

#include "bake_gl/bake_scene.h"
#include "bake_gl/progress.h"
#include "base/error.h"
#include "cmd/cli_util.h"
#include "cmd/commands.h"

namespace aof::cmd {

namespace {
struct BakeArgs {
  std::string scene;
  std::string out = "out";
  std::vector<std::string> objects;
  std::string res;
  std::optional<int> cube;
  std::optional<double> padding;
  std::string gl = "auto";
  int threads = 1;
  std::string method = "naive";
  std::string boundary = "fade";
  bool quiet = false;
  bool json = false;
};
}  // namespace

Action addBakeCommand(CLI::App& app) {
  auto args = std::make_shared<BakeArgs>();
  CLI::App* c = app.add_subcommand("bake", "Bake the AO fields of a glTF scene's objects");
  c->add_option("scene", args->scene, "glTF 2.0 scene (.gltf or .glb)")->required();
  c->add_option("-o,--output", args->out, "Output directory")->capture_default_str();
  c->add_option("--object", args->objects, "Bake this node (by name) instead of the extras.aofield nodes; repeatable");
  c->add_option("--res", args->res, "Voxel resolution X,Y,Z (overrides extras.aofield.res)");
  c->add_option("--cube", args->cube, "Cubemap face size in texels (default 32)");
  c->add_option("--padding", args->padding, "Box margin on every side, object units (overrides extras)");
  c->add_option("--gl", args->gl, "GL backend: auto, egl or osmesa")->capture_default_str();
  c->add_option("--threads", args->threads, "Worker threads, each with its own GL context")->capture_default_str();
  c->add_option("--method", args->method, "Bake method: " + bake::methodNames())->capture_default_str();
  c->add_option("--boundary", args->boundary, "Boundary treatment: fade, max or none")->capture_default_str();
  c->add_flag("--quiet", args->quiet, "No progress bar or messages");
  c->add_flag("--json", args->json, "Print a JSON summary on stdout");
  return [args]() {
    bake::BakeOptions o;
    o.outDir = args->out;
    o.objects = args->objects;
    if (!args->res.empty()) o.res = parseIntTriple(args->res, "--res");
    o.cube = args->cube;
    o.padding = args->padding;
    auto backend = gl::parseBackend(args->gl);
    if (!backend) throw Error("--gl '" + args->gl + "': expected auto, egl or osmesa");
    o.backend = *backend;
    if (args->threads < 1 || args->threads > 256) throw Error("--threads must be between 1 and 256");
    o.threads = args->threads;
    auto method = bake::parseMethod(args->method);
    if (!method) throw Error("--method '" + args->method + "': expected one of " + bake::methodNames());
    o.method = *method;
    auto boundary = parseBoundary(args->boundary);
    if (!boundary) throw Error("--boundary '" + args->boundary + "': expected fade, max or none");
    o.boundary = *boundary;
    o.progressBar = !args->quiet && bake::stderrIsTerminal();

    const Scene scene = Scene::load(args->scene);
    const bake::BakeSummary summary = bake::bakeScene(scene, o);
    if (summary.entries.empty()) {
      if (!args->quiet)
        std::fprintf(stderr, "aofield bake: %s: no node carries extras.aofield and no --object was given; nothing baked\n",
                     args->scene.c_str());
      if (args->json) std::cout << summary.toJson().dump(2) << "\n";
      return 0;
    }
    if (args->json) {
      std::cout << summary.toJson().dump(2) << "\n";
    } else if (!args->quiet) {
      std::printf("baked %zu field(s), %zu voxels in %.2f s (%.0f voxels/s) with %s\n", summary.entries.size(),
                  summary.voxels, summary.seconds, summary.seconds > 0 ? summary.voxels / summary.seconds : 0.0,
                  summary.glDescription.c_str());
      std::printf("outputs in %s (manifest.json)\n", o.outDir.string().c_str());
    }
    return 0;
  };
}

}  // namespace aof::cmd
