#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "bake_gl/bake_scene.h"
#include "bake_gl/progress.h"
#include "base/atomic_file.h"
#include "base/error.h"
#include "cmd/cli_util.h"
#include "cmd/commands.h"
#include "server/auth.h"
#include "server/local_bake.h"
#include "server/remote_bake.h"
#include "server/shard.h"
#include "server/shard_merge.h"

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
  std::string method{bake::toString(bake::BakeOptions{}.method)};  // the server's defaults too
  std::string boundary{toString(bake::BakeOptions{}.boundary)};
  double lodError = bake::BakeOptions{}.lodErrorTexels;
  double refine = bake::BakeOptions{}.refineTolerance;
  bool quiet = false;
  bool json = false;
  std::string server;
  std::string tokenFile;
  std::string shard;
  std::vector<std::string> merge;
  std::string decalRes;
  std::string decalMethod{bake::toString(bake::BakeOptions{}.decalMethod)};
  std::string decalInterior = "fill";
  int decalAzimuths = bake::BakeOptions{}.decalAzimuths;
  int decalRays = bake::BakeOptions{}.decalRays;
};

// The same files a local bake writes, from the server's verified bytes; the manifest last.
// Decals are baked here, before anything is written: the server bakes fields only.
bake::BakeSummary writeRemoteBake(const Scene& scene, server::RemoteBake remote,
                                  const bake::BakeOptions& o, const nlohmann::json& extraSettings,
                                  const std::vector<bake::DecalPlan>& decals,
                                  StagedDirectory& out) {
  std::vector<bake::DecalBakeResult> bakedDecals;
  std::string localGl;
  if (!decals.empty()) {
    bake::GlWorkerPool pool(o.backend, 1);
    localGl = pool.description();
    bakedDecals = bake::bakeDecals(pool, decals, o);
  }
  Manifest manifest;
  manifest.toolVersion = toolVersion();
  manifest.inputFile = scene.displayName();
  manifest.inputHash = scene.contentHash();
  manifest.settings = bake::bakeSettingsJson(o);
  manifest.settings["gl_context"] = remote.glDescription;
  manifest.settings.update(extraSettings);
  manifest.entries = remote.entries;
  out.fill([&] {
    for (const auto& [name, bytes] : remote.files)
      writeFileAtomically(out.staging() / name, std::string_view(bytes));
    for (size_t i = 0; i < decals.size(); ++i)
      manifest.entries.push_back(
          bake::writeBakedDecal(scene, decals[i], bakedDecals[i], o, out.staging()));
    manifest.write(out.staging() / "manifest.json");
  });
  out.commit("manifest.json");
  bake::BakeSummary summary;
  summary.entries = manifest.entries;
  for (size_t i = 0; i < decals.size(); ++i) {
    summary.decalTexels += static_cast<size_t>(decals[i].res.x) * decals[i].res.y;
    for (std::string& w : bake::decalWarnings(decals[i], bakedDecals[i]))
      summary.warnings.push_back(std::move(w));
  }
  summary.voxels = remote.voxels;
  summary.glDescription = remote.glDescription.empty() ? localGl : remote.glDescription;
  return summary;
}

}  // namespace

Action addBakeCommand(CLI::App& app) {
  auto args = std::make_shared<BakeArgs>();
  CLI::App* c =
      app.add_subcommand("bake", "Bake the AO fields and decals of a glTF scene's objects");
  c->add_option("scene", args->scene, "glTF 2.0 scene (.gltf or .glb); not with --merge");
  c->add_option("-o,--output", args->out, "Output directory")->capture_default_str();
  c->add_option(
      "--object", args->objects,
      "Bake this node (by name) instead of the extras.aofield / extras.aodecal nodes; repeatable");
  c->add_option("--res", args->res, "Voxel resolution X,Y,Z (overrides extras.aofield.res)");
  c->add_option("--cube", args->cube, "Cubemap face size in texels (default 32)");
  c->add_option("--padding", args->padding,
                "Field box margin on every side, object units (overrides extras.aofield.padding; "
                "decals keep extras.aodecal.padding)");
  c->add_option("--gl", args->gl, "GL backend: auto, egl or osmesa")->capture_default_str();
  c->add_option("--threads", args->threads, "Worker threads, each with its own GL context")
      ->capture_default_str();
  c->add_option("--method", args->method, "Bake method: " + bake::methodNames())
      ->capture_default_str();
  c->add_option("--lod-error", args->lodError,
                "raster: use a simplified mesh where its error stays under this many cubemap "
                "texels (0 = off)")
      ->capture_default_str();
  c->add_option(
       "--refine", args->refine,
       "Adaptive refinement: interpolate a voxel whose lattice neighbours' cone sums agree "
       "within this fraction of 2 pi, instead of rendering it (0 = off, at most 0.5)")
      ->capture_default_str();
  c->add_option("--boundary", args->boundary, "Boundary treatment: fade, max or none")
      ->capture_default_str();
  c->add_option("--decal-res", args->decalRes,
                "Decal texture size U,V (overrides extras.aodecal.res)");
  c->add_option("--decal-method", args->decalMethod,
                "Decal layers from: heightfield (integration over the rendered height field) or "
                "raycast (Embree)")
      ->capture_default_str();
  c->add_option(
       "--decal-interior", args->decalInterior,
       "Decal texels inside the object: fill (from outside neighbours) or keep (raw, shows halos)")
      ->capture_default_str();
  c->add_option("--decal-azimuths", args->decalAzimuths,
                "heightfield: azimuth directions per texel")
      ->capture_default_str();
  c->add_option("--decal-rays", args->decalRays,
                "raycast: rays per texel and layer (the nearest square: side x side strata)")
      ->capture_default_str();
  c->add_flag("--quiet", args->quiet, "No progress bar or messages");
  c->add_flag("--json", args->json, "Print a JSON summary on stdout");
  c->add_option("--server", args->server,
                "Bake on an aofield serve at this URL (http://HOST:PORT) instead of locally");
  c->add_option("--token-file", args->tokenFile,
                "With --server: file holding the server's bearer token");
  c->add_option("--shard", args->shard,
                "Bake only share K of N of the objects (K in 1..N; the same deal on every "
                "machine), for --merge");
  c->add_option("--merge", args->merge,
                "Join the output directories of all N shards into -o (no scene)")
      ->expected(1, -1);
  return [args, c]() {
    const bool explicitGl = c->count("--gl") > 0 || c->count("--threads") > 0;
    if (!args->merge.empty()) {
      if (!args->scene.empty())
        throw Error(
            "--merge joins finished shard directories; it takes no scene and no bake options");
      for (const CLI::Option* o : c->get_options()) {
        const std::string name = o->get_name();
        if (o->count() > 0 && name != "--merge" && name != "--output" && name != "--json" &&
            name != "--quiet")
          throw Error("--merge joins finished shard directories; " + name +
                      " is a bake option and does not go with it");
      }
      const server::MergeSummary m = server::mergeShards(
          std::vector<std::filesystem::path>(args->merge.begin(), args->merge.end()), args->out);
      if (args->json)
        std::cout << nlohmann::json{{"shards", m.shards},
                                    {"objects", m.objects},
                                    {"files", m.files}}
                         .dump(2)
                  << "\n";
      else if (!args->quiet)
        std::printf("merged %zu shard(s): %zu object(s) in %s (manifest.json)\n", m.shards,
                    m.objects, args->out.c_str());
      return 0;
    }
    if (args->scene.empty())
      throw Error("bake: a scene is required (or --merge DIR... to join shards)");
    if (!args->tokenFile.empty() && args->server.empty())
      throw Error("--token-file goes with --server");
    if (!args->server.empty() && explicitGl)
      throw Error(
          "--gl and --threads choose this machine's GL; with --server the server's --gl and "
          "--workers apply");

    bake::BakeOptions o;
    o.outDir = args->out;
    o.objects = args->objects;
    if (!args->res.empty()) o.res = parseIntTriple(args->res, "--res");
    o.cube = args->cube;
    o.padding = args->padding;
    auto backend = gl::parseBackend(args->gl);
    if (!backend) throw Error("--gl '" + args->gl + "': expected auto, egl or osmesa");
    o.backend = *backend;
    if (args->threads < 1 || args->threads > 256)
      throw Error("--threads must be between 1 and 256");
    o.threads = args->threads;
    auto method = bake::parseMethod(args->method);
    if (!method)
      throw Error("--method '" + args->method + "': expected one of " + bake::methodNames());
    o.method = *method;
    if (!(args->lodError >= 0.0 && args->lodError <= bake::kMaxLodErrorTexels))
      throw Error("--lod-error must be between 0 and 8 texels");
    o.lodErrorTexels = args->lodError;
    if (!(args->refine >= 0.0 && args->refine <= 0.5))
      throw Error("--refine must be between 0 and 0.5 (0 = off)");
    if (args->refine > 0.0 && !args->server.empty())
      throw Error("--refine is a local bake option; with --server the server's settings apply");
    o.refineTolerance = args->refine;
    auto boundary = parseBoundary(args->boundary);
    if (!boundary) throw Error("--boundary '" + args->boundary + "': expected fade, max or none");
    o.boundary = *boundary;
    if (!args->decalRes.empty()) o.decalRes = parseIntPair(args->decalRes, "--decal-res");
    auto decalMethod = bake::parseDecalMethod(args->decalMethod);
    if (!decalMethod)
      throw Error("--decal-method '" + args->decalMethod + "': expected heightfield or raycast");
    o.decalMethod = *decalMethod;
    if (args->decalInterior != "fill" && args->decalInterior != "keep")
      throw Error("--decal-interior '" + args->decalInterior + "': expected fill or keep");
    o.decalFillInterior = args->decalInterior == "fill";
    if (args->decalAzimuths < 4 || args->decalAzimuths > 1024)
      throw Error("--decal-azimuths must be between 4 and 1024");
    o.decalAzimuths = args->decalAzimuths;
    if (args->decalRays < 1 || args->decalRays > 65536)
      throw Error("--decal-rays must be between 1 and 65536");
    o.decalRays = args->decalRays;
    o.progressBar = !args->quiet && bake::stderrIsTerminal();
    std::optional<server::Shard> shard;
    if (!args->shard.empty()) shard = server::parseShard(args->shard);

    const Scene scene = Scene::load(args->scene);
    bake::BakeSummary summary;
    size_t fromCache = 0;
    if (args->server.empty() && !shard) {
      summary = bake::bakeScene(scene, o);
    } else {
      const auto start = std::chrono::steady_clock::now();
      const std::vector<bake::ObjectPlan> all = bake::planBake(scene, o);
      const std::vector<bake::DecalPlan> allDecals = bake::planDecals(scene, o);
      std::vector<bake::ObjectPlan> plans = all;
      std::vector<bake::DecalPlan> decals = allDecals;
      nlohmann::json extra = nlohmann::json::object();
      if (shard) {
        extra["shard"] = server::shardJson(*shard, all, allDecals, o);
        plans = server::shareOf(all, *shard);
        if (!server::shardBakesDecals(*shard)) decals.clear();
      }
      if (!args->server.empty()) {
        if (!plans.empty() || !decals.empty() || shard) {
          server::RemoteOptions remote{args->server, std::nullopt, o.progressBar};
          if (!args->tokenFile.empty()) remote.token = server::readTokenFile(args->tokenFile);
          StagedDirectory out(o.outDir);  // before the server's work: -o must be writable
          server::RemoteBake r =
              plans.empty() ? server::RemoteBake{} : server::bakeRemotely(scene, plans, o, remote);
          fromCache = r.fromCache;
          summary = writeRemoteBake(scene, std::move(r), o, extra, decals, out);
        }
      } else {
        summary = server::bakeShareLocally(scene, all, plans, *shard, o);
      }
      summary.seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    summary.warnings.insert(summary.warnings.begin(), scene.warnings().begin(),
                            scene.warnings().end());
    for (const std::string& w : summary.warnings)
      std::fprintf(stderr, "aofield bake: warning: %s\n", w.c_str());
    nlohmann::json report = summary.toJson();
    if (!args->server.empty()) {
      report["server"] = args->server;
      report["from_cache"] = fromCache;
    }
    if (shard) report["shard"] = args->shard;
    if (summary.entries.empty() && !shard) {
      const std::string nothing = args->scene +
                                  ": no node carries extras.aofield or extras.aodecal and no "
                                  "--object was given; nothing baked";
      if (!args->quiet) std::fprintf(stderr, "aofield bake: %s\n", nothing.c_str());
      report["warnings"].push_back(nothing);
      if (args->json) std::cout << report.dump(2) << "\n";
      return 0;
    }
    if (args->json) {
      std::cout << report.dump(2) << "\n";
    } else if (!args->quiet) {
      const size_t decals = static_cast<size_t>(
          std::count_if(summary.entries.begin(), summary.entries.end(),
                        [](const ManifestEntry& e) { return e.kind == "decal"; }));
      std::printf(
          "baked %zu field(s), %zu voxels, %zu decal(s) in %.2f s (%.0f voxels/s) with %s",
          summary.entries.size() - decals, summary.voxels, decals, summary.seconds,
          summary.seconds > 0 ? summary.voxels / summary.seconds : 0.0,
          summary.glDescription.empty() ? "no GL (empty share)" : summary.glDescription.c_str());
      if (!args->server.empty())
        std::printf(" on %s (%zu from its cache)", args->server.c_str(), fromCache);
      if (shard) std::printf(" [shard %s]", args->shard.c_str());
      std::printf("\noutputs in %s (manifest.json)\n", o.outDir.string().c_str());
    }
    return 0;
  };
}

}  // namespace aof::cmd
