// OSMesa: Mesa's off-screen renderer, desktop OpenGL core profile.  It renders into a
// caller-owned buffer; ours is 1x1 because all work goes to framebuffer objects.
#include <array>

#include "base/error.h"
#include "gl/context.h"
#include "gl/osmesa_native.h"

namespace aof::gl {
namespace {

class OSMesaBackendContext final : public Context {
 public:
  OSMesaBackendContext() {
    for (auto [major, minor] : {std::pair{4, 5}, std::pair{3, 3}}) {
      context_ = osmesa::createCoreContext(major, minor);
      if (context_) break;
    }
    if (!context_)
      throw Error("OSMesaCreateContextAttribs failed for OpenGL 4.5 and 3.3 core profiles");
    makeCurrent();
    finishSetup(Backend::OSMesa, "OSMesa",
                [](const char* name) { return osmesa::procAddress(name); });
  }
  ~OSMesaBackendContext() override { osmesa::destroy(context_); }

  void makeCurrent() override {
    if (!osmesa::makeCurrent(context_, pixel_.data())) throw Error("OSMesaMakeCurrent failed");
  }

 private:
  void* context_ = nullptr;
  std::array<unsigned char, 4> pixel_{};
};

}  // namespace

std::unique_ptr<Context> createOSMesaContext() {
  return std::make_unique<OSMesaBackendContext>();
}

}  // namespace aof::gl
