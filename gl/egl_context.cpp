// EGL on Mesa's surfaceless platform, falling back to the device platform.  The display is
// asked for explicitly: EGL_DEFAULT_DISPLAY would try X11 on a machine that has none.
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdio>
#include <string>
#include <vector>

#include "base/error.h"
#include "gl/context.h"

namespace aof::gl {
namespace {

std::string eglErrorName(EGLint e) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "EGL error 0x%04x", e);
  return buf;
}

class EglContext final : public Context {
 public:
  EglContext() {
    const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    const std::string ext = clientExtensions ? clientExtensions : "";
    auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!getPlatformDisplay) throw Error("eglGetPlatformDisplayEXT is not available");
    std::string platform, why;
    if (ext.find("EGL_MESA_platform_surfaceless") != std::string::npos) {
      display_ = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
      if (display_ != EGL_NO_DISPLAY && eglInitialize(display_, nullptr, nullptr)) {
        platform = "EGL surfaceless";
      } else {
        why = "surfaceless platform: " + eglErrorName(eglGetError());
        display_ = EGL_NO_DISPLAY;
      }
    } else {
      why = "no EGL_MESA_platform_surfaceless";
    }
    if (display_ == EGL_NO_DISPLAY && ext.find("EGL_EXT_platform_device") != std::string::npos) {
      auto queryDevices =
          reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
      EGLint count = 0;
      if (queryDevices && queryDevices(0, nullptr, &count) && count > 0) {
        std::vector<EGLDeviceEXT> devices(static_cast<size_t>(count));
        queryDevices(count, devices.data(), &count);
        for (EGLDeviceEXT d : devices) {
          display_ = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, d, nullptr);
          if (display_ != EGL_NO_DISPLAY && eglInitialize(display_, nullptr, nullptr)) {
            platform = "EGL device";
            break;
          }
          display_ = EGL_NO_DISPLAY;
        }
      }
      if (display_ == EGL_NO_DISPLAY) why += "; device platform: no usable device";
    }
    if (display_ == EGL_NO_DISPLAY) throw Error(why);
    if (!eglBindAPI(EGL_OPENGL_ES_API))
      throw Error("eglBindAPI(OpenGL ES): " + eglErrorName(eglGetError()));

    EGLConfig config = nullptr;
    const EGLint configAttribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_NONE};
    EGLint numConfigs = 0;
    if (!eglChooseConfig(display_, configAttribs, &config, 1, &numConfigs) || numConfigs == 0)
      config = nullptr;
    for (EGLint minor : {2, 1}) {
      const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, minor,
                                EGL_NONE};
      context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, attribs);
      if (context_ != EGL_NO_CONTEXT) break;
    }
    if (context_ == EGL_NO_CONTEXT)
      throw Error(platform + ": no OpenGL ES 3.1+ context (" + eglErrorName(eglGetError()) + ")");
    makeCurrent();
    finishSetup(Backend::Egl, platform,
                [](const char* name) { return reinterpret_cast<void*>(eglGetProcAddress(name)); });
  }

  // The display is not terminated: EGL displays are shared process-wide, and terminating one
  // would tear down every other context made on it.
  ~EglContext() override {
    if (eglGetCurrentContext() == context_)
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
  }

  void makeCurrent() override {
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
      throw Error("eglMakeCurrent: " + eglErrorName(eglGetError()));
  }

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace

std::unique_ptr<Context> createEglContext() {
  return std::make_unique<EglContext>();
}

}  // namespace aof::gl
