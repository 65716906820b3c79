# Numerical stability on the stiff and extreme cases (docs/stability.md).
add_executable(stability_tests stability_test.cpp stability_bake_test.cpp)
target_link_libraries(stability_tests PRIVATE aofield_apply aofield_bake aofield_gbuffer GTest::gtest_main)
target_compile_definitions(stability_tests PRIVATE AOFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(stability_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
# scenes/extreme is generated: the committed files must be what the script writes.
add_test(NAME extreme_scenes_up_to_date
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/make_extreme_scenes.py --check)
