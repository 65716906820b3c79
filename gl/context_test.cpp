#include "gl/context.h"

#include <gtest/gtest.h>

#include "gl/program.h"

namespace aof::gl {
namespace {

void expectWorks(Backend b) {
  std::unique_ptr<Context> ctx = createContext(b);
  ASSERT_TRUE(ctx);
  EXPECT_EQ(ctx->backend(), b);
  EXPECT_NE(ctx->description().find("llvmpipe"), std::string::npos) << ctx->description();
  // The shared shader source compiles on this backend (the bake defines the tie bias).
  Program p = buildProgram(*ctx, {.vertex = "cube_coverage.vert", .fragment = "cube_coverage.frag"},
                           {"COINCIDENT_FACES 1.0e-5"});
  EXPECT_TRUE(p);
}

TEST(Context, EglSurfaceless) {
  expectWorks(Backend::Egl);
}
TEST(Context, OSMesa) {
  expectWorks(Backend::OSMesa);
}
TEST(Context, AutoPrefersEgl) {
  EXPECT_EQ(createContext(Backend::Auto)->backend(), Backend::Egl);
}
TEST(Context, BothInOneProcess) {
  auto a = createContext(Backend::Egl);
  auto b = createContext(Backend::OSMesa);
  a->makeCurrent();
  EXPECT_EQ(a->api().GetError(), static_cast<GLenum>(GL_NO_ERROR));
  b->makeCurrent();
  EXPECT_EQ(b->api().GetError(), static_cast<GLenum>(GL_NO_ERROR));
}

}  // namespace
}  // namespace aof::gl
