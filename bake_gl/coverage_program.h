// The coverage program of the GL bake methods: a method's vertex shader with
// shaders/cube_coverage.frag, which needs `inverseFar` set per draw (1 / the largest far
// plane of the faces it draws).
#pragma once

#include "gl/context.h"
#include "gl/program.h"

namespace aof::bake {

gl::Program buildCoverageProgram(gl::Context& ctx, const char* vertexShader);

}  // namespace aof::bake
