# aofield_bake: the AO field baker (cubemap renders through the GL backends).
add_library(aofield_bake STATIC
  bake_scene.cpp cone.cpp coverage_program.cpp cubemap.cpp decal_baker.cpp decal_fixup.cpp decal_heightfield.cpp decal_occlusion.cpp decal_plan.cpp face_clip.cpp field_baker.cpp field_fixup.cpp naive_renderer.cpp progress.cpp raster_renderer.cpp raycast_renderer.cpp winding.cpp
  worker_pool.cpp)
find_package(meshoptimizer REQUIRED)
target_link_libraries(aofield_bake PUBLIC aofield_base aofield_gl Threads::Threads PRIVATE aofield_raytrace meshoptimizer::meshoptimizer)

add_executable(bake_tests cubemap_test.cpp face_clip_test.cpp field_fixup_test.cpp raster_bake_test.cpp sphere_bake_test.cpp winding_test.cpp)
target_link_libraries(bake_tests PRIVATE aofield_bake GTest::gtest_main)
gtest_discover_tests(bake_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Benchmarks for scripts/bench-bake (not tests: they print figures).
add_executable(bake_bench bake_bench.cpp)
target_link_libraries(bake_bench PRIVATE aofield_bake)
