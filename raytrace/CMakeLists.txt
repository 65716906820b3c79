# aofield_raytrace: Embree ray queries against triangle meshes, for the ray-cast bake and the
# ground truth.
add_library(aofield_raytrace STATIC ray_scene.cpp)
target_link_libraries(aofield_raytrace PUBLIC aofield_base embree)

add_executable(raytrace_tests ray_scene_test.cpp)
target_link_libraries(raytrace_tests PRIVATE aofield_raytrace GTest::gtest_main)
gtest_discover_tests(raytrace_tests DISCOVERY_TIMEOUT 60)
