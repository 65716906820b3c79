# The G-buffer pass: the scene rasterised through a GL backend.
add_library(aofield_gbuffer STATIC gbuffer_renderer.cpp)
target_link_libraries(aofield_gbuffer PUBLIC aofield_base aofield_gl)

add_executable(gbuffer_tests gbuffer_renderer_test.cpp)
target_link_libraries(gbuffer_tests PRIVATE aofield_gbuffer GTest::gtest_main)
target_compile_definitions(gbuffer_tests PRIVATE AOFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(gbuffer_tests DISCOVERY_TIMEOUT 60)
