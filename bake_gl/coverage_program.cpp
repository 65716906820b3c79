#include "bake_gl/coverage_program.h"

#include <cstdio>
#include <string>

#include "bake_gl/cone.h"

namespace aof::bake {

gl::Program buildCoverageProgram(gl::Context& ctx, const char* vertexShader) {
  char tie[48];
  std::snprintf(tie, sizeof tie, "COINCIDENT_FACES %.9e", static_cast<float>(kCoincidentFaces));
  return gl::buildProgram(ctx, {.vertex = vertexShader, .fragment = "cube_coverage.frag"},
                          {std::string(tie)});
}

}  // namespace aof::bake
