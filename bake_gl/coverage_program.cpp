#include "bake_gl/coverage_program.h"

#include "bake_gl/cone.h"

namespace aof::bake {

gl::Program buildCoverageProgram(gl::Context& ctx, const char* vertexShader) {
  return gl::buildProgram(ctx, {.vertex = vertexShader, .fragment = "cube_coverage.frag"},
                          {"COINCIDENT_FACES " + gl::glslFloat(kCoincidentFaces)});
}

}  // namespace aof::bake
