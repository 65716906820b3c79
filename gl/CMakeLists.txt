# Headless OpenGL: EGL (surfaceless / device) and OSMesa contexts, RAII objects, shaders.
add_library(aofield_gl STATIC
  api.cpp context.cpp egl_context.cpp osmesa_context.cpp osmesa_native.cpp program.cpp)
file(GLOB AOFIELD_SHADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.vert ${PROJECT_SOURCE_DIR}/shaders/*.frag ${PROJECT_SOURCE_DIR}/shaders/*.comp ${PROJECT_SOURCE_DIR}/shaders/*.glsl)
aofield_embed_files(aofield_gl ${AOFIELD_SHADERS})
target_include_directories(aofield_gl PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(aofield_gl PUBLIC aofield_base PRIVATE PkgConfig::EGL PkgConfig::OSMESA)

add_executable(gl_tests context_test.cpp)
target_link_libraries(gl_tests PRIVATE aofield_gl GTest::gtest_main)
gtest_discover_tests(gl_tests DISCOVERY_TIMEOUT 60)
