# The Cell SPU simulator core: local store, main memory, MFC, SIMD machines, timing replay.
# Works standalone under any top-level project (add_subdirectory) as well as under the
# project's own.
if(NOT TARGET nlohmann_json::nlohmann_json)
  find_package(nlohmann_json 3 REQUIRED)
endif()

add_library(aofield_spu_core STATIC
  dma.cpp
  job_trace.cpp
  local_store.cpp
  main_memory.cpp
  memory_bus.cpp
  simd_counting.cpp
  simd_native.cpp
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
