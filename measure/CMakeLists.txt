# aofield_measure: ground-truth AO by ray tracing (Embree) and the statistics that compare
# an AO image against it.
add_library(aofield_measure STATIC compare.cpp truth.cpp)
target_link_libraries(aofield_measure PUBLIC aofield_base aofield_raytrace PRIVATE Threads::Threads)

add_executable(measure_tests
  compare_test.cpp sampling_test.cpp truth_test.cpp
  # test references
  polygon_occlusion.cpp sphere_plane_gbuffer.cpp)
target_link_libraries(measure_tests PRIVATE aofield_measure GTest::gtest_main)
target_compile_definitions(measure_tests PRIVATE AOFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(measure_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
