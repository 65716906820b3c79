#include "gl/osmesa_native.h"

#include <GL/osmesa.h>

namespace aof::gl::osmesa {

void* createCoreContext(int major, int minor) {
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         major,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         minor,
                         0};
  return OSMesaCreateContextAttribs(attribs, nullptr);
}

bool makeCurrent(void* context, unsigned char* rgbaPixel) {
  return OSMesaMakeCurrent(static_cast<OSMesaContext>(context), rgbaPixel, GL_UNSIGNED_BYTE, 1, 1);
}

void destroy(void* context) {
  OSMesaDestroyContext(static_cast<OSMesaContext>(context));
}

void* procAddress(const char* name) {
  return reinterpret_cast<void*>(OSMesaGetProcAddress(name));
}

}  // namespace aof::gl::osmesa
