// A thin wrapper over <GL/osmesa.h>, kept in its own translation unit because that header
// pulls in desktop <GL/gl.h>, which clashes with the ES headers the rest of gl/ uses.
#pragma once

namespace aof::gl::osmesa {

void* createCoreContext(int major, int minor);  // nullptr on failure
bool makeCurrent(void* context, unsigned char* rgbaPixel);
void destroy(void* context);
void* procAddress(const char* name);

}  // namespace aof::gl::osmesa
