// Bake benchmarks (not tests: the figures depend on the machine and its load).
//   bake_bench peak [--gl egl|osmesa] [--cube N] [--seconds S]
//     the rasteriser's throughput on plain instanced triangles of the bake's size
//   bake_bench voxels SCENE [--object NAME]... [--res X,Y,Z] [--cube N] [--gl B] [--threads N]
//                     [--methods
//                     M[:lod=E][:refine=T][:cube=N][:cull=0][:backcull=0][:conecull=0][:samplecull=0][:edgecull=0][:interiorcull=0],...]
//                     [--lod-error E]
//                     [--truth-cube N]
//     each method through bakeField over the scene's fields: voxels/s, the error in A against
//     a high-sample truth (raycast at --truth-cube), and the raster method's triangles/s
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <sys/resource.h>

#include "bake_gl/bake_scene.h"
#include "bake_gl/coverage_program.h"
#include "bake_gl/field_baker.h"
#include "bake_gl/naive_renderer.h"
#include "bake_gl/raster_renderer.h"
#include "bake_gl/raycast_renderer.h"
#include "base/error.h"
#include "gl/objects.h"
#include "gl/program.h"

namespace aof::bake {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
// CPU seconds of every thread of the process (llvmpipe's rasteriser threads included).
double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Args {
  std::string mode, scene;
  std::vector<std::string> objects;
  std::optional<glm::ivec3> res;
  int cube = kDefaultCube;
  gl::Backend backend = gl::Backend::Egl;
  std::vector<std::string> methods{"naive", "raster"};
  int threads = 1;
  double lodError = BakeOptions{}.lodErrorTexels;
  double seconds = 2.0;
  double triangleSize = 1.0;
  bool whole = false;
  int truthCube = 0;
};

Args parse(int argc, char** argv) {
  Args a;
  if (argc < 2) throw Error("usage: bake_bench peak|voxels [SCENE] [options]");
  a.mode = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string k = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw Error(k + " needs a value");
      return argv[++i];
    };
    if (k == "--object")
      a.objects.push_back(value());
    else if (k == "--res") {
      glm::ivec3 r;
      if (std::sscanf(value().c_str(), "%d,%d,%d", &r.x, &r.y, &r.z) != 3)
        throw Error("--res X,Y,Z");
      a.res = r;
    } else if (k == "--cube")
      a.cube = std::stoi(value());
    else if (k == "--gl")
      a.backend = gl::parseBackend(value()).value_or(gl::Backend::Egl);
    else if (k == "--methods") {
      a.methods.clear();
      std::string v = value();
      for (size_t at = 0; at <= v.size();) {
        const size_t comma = std::min(v.find(',', at), v.size());
        a.methods.push_back(v.substr(at, comma - at));
        at = comma + 1;
      }
    } else if (k == "--threads")
      a.threads = std::stoi(value());
    else if (k == "--lod-error")
      a.lodError = std::stod(value());
    else if (k == "--seconds")
      a.seconds = std::stod(value());
    else if (k == "--triangle")
      a.triangleSize = std::stod(value());
    else if (k == "--truth-cube")
      a.truthCube = std::stoi(value());
    else if (k == "--whole")
      a.whole = true;
    else if (a.scene.empty() && k[0] != '-')
      a.scene = k;
    else
      throw Error("unknown argument " + k);
  }
  return a;
}

// Plain instanced triangles: a grid of right triangles with legs of `a.triangleSize` tile
// pixels filling a cube-sized tile, one instance per tile of a 6 x 32 atlas, depth-tested
// into RGBA8 with the bake's fragment shader.  What the rasteriser can do at best with
// triangles of the bake's size: no clipping, no culling, one draw per 192 tiles.
int peak(const Args& a) {
  auto ctx = gl::createContext(a.backend);
  ctx->makeCurrent();
  const gl::Api& g = ctx->api();
  std::printf("GL: %s\n", ctx->description().c_str());
  const int n = a.cube, cols = 6, rows = 32, w = cols * n, h = rows * n;
  // One instance per tile, or (--whole) one mesh over the whole atlas drawn once.
  const double step = a.triangleSize;
  const int cellsX = std::max(1, static_cast<int>((a.whole ? w : n) / step));
  const int cellsY = std::max(1, static_cast<int>((a.whole ? h : n) / step));
  const int instances = a.whole ? 1 : cols * rows;
  std::vector<glm::vec3> vertices;
  std::vector<uint32_t> indices;
  for (int j = 0; j <= cellsY; ++j)
    for (int i = 0; i <= cellsX; ++i)
      vertices.push_back({static_cast<float>(i * step), static_cast<float>(j * step),
                          static_cast<float>(((i * 7 + j * 13) % 17) / 17.0 * 1.8 - 0.9)});
  for (int j = 0; j < cellsY; ++j)
    for (int i = 0; i < cellsX; ++i) {
      const uint32_t v = static_cast<uint32_t>(j * (cellsX + 1) + i),
                     up = v + static_cast<uint32_t>(cellsX + 1);
      for (uint32_t k : {v, v + 1, up + 1, v, up + 1, up}) indices.push_back(k);
    }
  gl::Program program = buildCoverageProgram(*ctx, "bake_peak.vert");
  gl::VertexArray vao(g);
  gl::Buffer vbo(g), ibo(g);
  g.BindVertexArray(vao.id());
  g.BindBuffer(GL_ARRAY_BUFFER, vbo.id());
  g.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(glm::vec3)),
               vertices.data(), GL_STATIC_DRAW);
  g.EnableVertexAttribArray(0);
  g.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
  g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo.id());
  g.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * 4), indices.data(),
               GL_STATIC_DRAW);
  gl::Texture color(g);
  g.BindTexture(GL_TEXTURE_2D, color.id());
  g.TexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA8, w, h);
  gl::Renderbuffer depth(g);
  g.BindRenderbuffer(GL_RENDERBUFFER, depth.id());
  g.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
  gl::Framebuffer fbo(g);
  g.BindFramebuffer(GL_FRAMEBUFFER, fbo.id());
  g.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color.id(), 0);
  g.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth.id());
  g.Viewport(0, 0, w, h);
  g.UseProgram(program.id());
  g.Uniform1i(g.GetUniformLocation(program.id(), "tileSize"), n);
  g.Uniform2i(g.GetUniformLocation(program.id(), "tiles"), cols, rows);
  g.Uniform1f(g.GetUniformLocation(program.id(), "inverseFar"), 1.0f / 3.0f);  // w <= 2.9
  g.Uniform2f(g.GetUniformLocation(program.id(), "atlasSize"), static_cast<float>(w),
              static_cast<float>(h));
  g.Enable(GL_DEPTH_TEST);
  g.DepthFunc(GL_LESS);
  const size_t perDraw = indices.size() / 3 * static_cast<size_t>(instances);
  auto draw = [&] {
    g.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    g.DrawElementsInstanced(GL_TRIANGLES, static_cast<GLsizei>(indices.size()), GL_UNSIGNED_INT,
                            nullptr, instances);
  };
  draw();
  g.Finish();
  size_t draws = 0;
  const double c0 = cpuSeconds();
  const auto t0 = Clock::now();
  while (since(t0) < a.seconds) {
    draw();
    g.Finish();
    ++draws;
  }
  const double s = since(t0), c = cpuSeconds() - c0;
  gl::checkError(g, "peak");
  std::printf(
      "peak: %zu triangles per draw (legs %.2f px, tile %d), %zu draws in %.3f s (%.3f CPU s): "
      "%.2f M triangles/s, %.2f M per CPU s\n",
      perDraw, step, n, draws, s, c, perDraw * draws / s / 1e6, perDraw * draws / c / 1e6);
  return 0;
}

struct Run {
  std::string label;
  FieldBakeRequest req;
};

// Each method in turn through bakeField (the bake's own path: fix-up and boundary included)
// against a high-sample truth: the raycast method at --truth-cube, same voxels.
int voxels(const Args& a) {
  const Scene scene = Scene::load(a.scene);
  BakeOptions o;
  o.objects = a.objects;
  o.res = a.res;
  o.cube = a.cube;
  GlWorkerPool pool(a.backend, a.threads);
  std::printf("GL: %s; %d context(s)\n", pool.description().c_str(), pool.size());
  const std::vector<ObjectPlan> plans = planBake(scene, o);
  std::vector<FieldVolume> truth;
  size_t triangles = 0;
  for (const ObjectPlan& p : plans) {
    triangles += p.geometry.triangleCount();
    if (a.truthCube <= 0) continue;
    FieldBakeRequest t{.object = &p.geometry,
                       .res = p.res,
                       .box = p.box,
                       .cube = a.truthCube,
                       .method = Method::Raycast};
    truth.push_back(bakeField(pool, t).field);
  }
  std::printf("%zu object(s), %zu triangles; truth: raycast cube %d\n", plans.size(), triangles,
              a.truthCube);
  // tri/voxel: (triangle, face) pairs submitted per rendered voxel; backcull: the share of
  // rendered voxels outside every closed component (their back faces culled); inside: the
  // share of all voxels proven inside one (not rendered, any method).
  std::printf("%-28s %7s %8s %9s %10s %10s %9s %11s %9s %12s %10s %8s %7s\n", "method", "voxels",
              "rendered", "seconds", "voxels/s", "MAE(A)", "max|dA|", "Mtri/s", "CPU_s",
              "voxels/CPU_s", "tri/voxel", "backcull", "inside");
  // Objects outer, methods inner: on a shared machine the load drifts, and the methods'
  // ratios should see the same load.
  struct Tally {
    size_t voxels = 0, rendered = 0, submitted = 0, culling = 0, inside = 0;
    double seconds = 0.0, cpu = 0.0, errorSum = 0.0, errorMax = 0.0;
  };
  std::vector<Tally> tally(a.methods.size());
  for (size_t i = 0; i < plans.size(); ++i) {
    const ObjectPlan& p = plans[i];
    for (size_t m = 0; m < a.methods.size(); ++m) {
      FieldBakeRequest req{.object = &p.geometry, .res = p.res, .box = p.box, .cube = p.cube};
      // LABEL: METHOD[:lod=E][:refine=T][:cube=N][:cull=0][:backcull=0][:conecull=0][:samplecull=0]
      //        [:edgecull=0][:interiorcull=0]
      const std::string& label = a.methods[m];
      req.method = parseMethod(label.substr(0, label.find(':'))).value_or(Method::Raster);
      req.lodErrorTexels = a.lodError;
      for (size_t at = label.find(':'); at != std::string::npos; at = label.find(':', at + 1)) {
        const std::string opt = label.substr(at + 1, label.find(':', at + 1) - at - 1);
        if (opt.rfind("lod=", 0) == 0)
          req.lodErrorTexels = std::stod(opt.substr(4));
        else if (opt.rfind("refine=", 0) == 0)
          req.refineTolerance = std::stod(opt.substr(7));
        else if (opt.rfind("cube=", 0) == 0)
          req.cube = std::stoi(opt.substr(5));
        else if (opt == "cull=0")
          req.cullBackFaces = req.cullSampleless = false;
        else if (opt == "backcull=0")
          req.cullBackFaces = false;
        else if (opt == "conecull=0")
          req.cullCones = false;
        else if (opt == "interiorcull=0")
          req.cullInterior = false;
        else if (opt == "edgecull=0")
          req.cullEdges = false;
        else if (opt == "samplecull=0")
          req.cullSampleless = false;
        else
          throw Error("unknown method option " + opt);
      }
      const double cpu0 = cpuSeconds();
      const FieldBakeResult r = bakeField(pool, req);
      Tally& t = tally[m];
      t.cpu += cpuSeconds() - cpu0;
      t.voxels += r.field.voxelCount();
      t.rendered += r.renderedVoxels;
      t.submitted += r.raster.trianglesSubmitted;
      t.culling += r.raster.voxelsCullingBackFaces;
      t.inside += r.provenInteriorVoxels;
      t.seconds += r.seconds;
      if (i < truth.size())
        for (size_t v = 0; v < r.field.voxelCount(); ++v) {
          const double e = std::abs(r.field.voxels[v].w - truth[i].voxels[v].w);
          t.errorSum += e;
          t.errorMax = std::max(t.errorMax, e);
        }
    }
  }
  for (size_t m = 0; m < a.methods.size(); ++m) {
    const Tally& t = tally[m];
    std::printf(
        "%-28s %7zu %8zu %9.3f %10.0f %10.5f %9.4f %11.2f %9.3f %12.0f %10.0f %8.2f %7.2f\n",
        a.methods[m].c_str(), t.voxels, t.rendered, t.seconds, t.voxels / t.seconds,
        truth.empty() ? 0.0 : t.errorSum / t.voxels, t.errorMax, t.submitted / t.seconds / 1e6,
        t.cpu, t.voxels / t.cpu,
        static_cast<double>(t.submitted) / static_cast<double>(std::max<size_t>(t.rendered, 1)),
        static_cast<double>(t.culling) / static_cast<double>(std::max<size_t>(t.rendered, 1)),
        static_cast<double>(t.inside) / static_cast<double>(t.voxels));
  }
  return 0;
}

}  // namespace
}  // namespace aof::bake

int main(int argc, char** argv) {
  try {
    const aof::bake::Args a = aof::bake::parse(argc, argv);
    if (a.mode == "peak") return aof::bake::peak(a);
    if (a.mode == "voxels") return aof::bake::voxels(a);
    throw aof::Error("unknown mode " + a.mode);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bake_bench: %s\n", e.what());
    return 2;
  }
}
