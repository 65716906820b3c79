# The Cell SPU simulator core: local store, main memory, MFC, SIMD machines, timing replay.
# Works standalone under any top-level project (add_subdirectory) as well as under the
# project's own.
if(NOT TARGET nlohmann_json::nlohmann_json)
  find_package(nlohmann_json 3 REQUIRED)
endif()

add_library(aofield_spu_core STATIC
  decal_pass.cpp
  dma.cpp
  job_trace.cpp
  kernel_costs.cpp
  local_store.cpp
  main_memory.cpp
  memory_bus.cpp
  receiver_classes.cpp
  simd_counting.cpp
  simd_native.cpp
  spu_stats.cpp
  texture_windows.cpp
  tile_job.cpp
  timeline.cpp
  timing.cpp
  trace_json.cpp
)
target_compile_features(aofield_spu_core PUBLIC cxx_std_20)
# Headers are included as "spu_sim/<name>.h".
target_include_directories(aofield_spu_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_options(aofield_spu_core PUBLIC -msse4.1 PRIVATE -Wall -Wextra)
target_link_libraries(aofield_spu_core PUBLIC nlohmann_json::nlohmann_json)

if(NOT TARGET GTest::gtest_main)
  find_package(GTest REQUIRED)
endif()
include(GoogleTest)

file(GLOB spu_core_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(spu_core_tests ${spu_core_test_sources})
target_compile_options(spu_core_tests PRIVATE -Wall -Wextra)
target_link_libraries(spu_core_tests PRIVATE aofield_spu_core GTest::gtest_main)
gtest_discover_tests(spu_core_tests TEST_PREFIX "spu_core.")

# The SPU apply engine on top of the core: needs the project's apply library (GBuffer,
# FieldSet, the Engine interface), so it exists only inside the project.
if(TARGET aofield_apply)
  add_library(aofield_spu STATIC decal_frame.cpp frame_memory.cpp spu_engine.cpp)
  target_compile_options(aofield_spu PRIVATE -Wall -Wextra)
  target_link_libraries(aofield_spu PUBLIC aofield_spu_core aofield_apply)

  # Engine tests bake fields and render G-buffers with GL, like apply/engines_test.cpp.
  file(GLOB spu_engine_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine_tests/*.cpp)
  add_executable(spu_engine_tests ${spu_engine_test_sources})
  target_compile_options(spu_engine_tests PRIVATE -Wall -Wextra)
  target_link_libraries(spu_engine_tests PRIVATE aofield_spu aofield_bake aofield_gbuffer GTest::gtest_main)
  target_compile_definitions(spu_engine_tests PRIVATE AOFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(spu_engine_tests TEST_PREFIX "spu_engine." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endif()
