#include <cstdio>

#include "base/atomic_file.h"
#include "base/camera.h"
#include "base/error.h"
#include "base/scene.h"
#include "cmd/commands.h"
#include "gbuffer/gbuffer_renderer.h"
#include "gl/context.h"

namespace aof::cmd {

Action addGbufferCommand(CLI::App& app) {
  struct Args {
    std::string scene, camera, size = "1280x720", out, gl = "auto";
  };
  auto a = std::make_shared<Args>();
  CLI::App* c = app.add_subcommand(
      "gbuffer", "Rasterise a scene into an EXR G-buffer (depth, normal, node index)");
  c->add_option("scene", a->scene, "glTF 2.0 scene")->required();
  c->add_option("--camera", a->camera,
                "Camera node name, camera index, or eye=X,Y,Z;target=X,Y,Z;up=X,Y,Z;fov=DEG")
      ->required();
  c->add_option("--size", a->size, "Image size WxH")->capture_default_str();
  c->add_option("-o,--output", a->out, "Output G-buffer EXR")->required();
  c->add_option("--gl", a->gl, "GL backend: auto, egl or osmesa")->capture_default_str();
  return [a]() {
    const glm::ivec2 size = parseImageSize(a->size);
    auto backend = gl::parseBackend(a->gl);
    if (!backend) throw Error("--gl '" + a->gl + "': expected auto, egl or osmesa");
    OutputFiles outputs;
    outputs.addInput(a->scene, "the scene");
    const std::filesystem::path& gbufferPath = outputs.add(a->out, "--output");
    const Scene scene = Scene::load(a->scene);
    const Camera camera = resolveCamera(scene, a->camera, size.x, size.y);
    auto ctx = gl::createContext(*backend);
    const GBuffer g = renderGBuffer(*ctx, scene, camera);
    outputs.write(gbufferPath, [&](const auto& p) { g.write(p); });
    outputs.commit();
    size_t covered = 0;
    for (size_t i = 0; i < g.pixels(); ++i) covered += g.isBackground(i) ? 0 : 1;
    std::printf("gbuffer %dx%d: %zu surface pixels -> %s\n", size.x, size.y, covered,
                a->out.c_str());
    return 0;
  };
}

}  // namespace aof::cmd
