# aofield_apply: applying fields to a G-buffer: the reference engine (the oracle) and the GL
# engine (deferred-light boxes).
add_library(aofield_apply STATIC decal_eval.cpp field_eval.cpp field_set.cpp gl_engine.cpp reference_engine.cpp)
target_link_libraries(aofield_apply PUBLIC aofield_base aofield_gl)

add_executable(apply_tests analytic_test.cpp decal_test.cpp engines_test.cpp ${PROJECT_SOURCE_DIR}/measure/sphere_plane_gbuffer.cpp)
target_link_libraries(apply_tests PRIVATE aofield_apply aofield_bake aofield_gbuffer aofield_measure GTest::gtest_main)
target_compile_definitions(apply_tests PRIVATE AOFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(apply_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
