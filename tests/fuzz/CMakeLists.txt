# The fuzz targets (tests/fuzz/fuzz_*.cpp).  They link aofield_base only (no GL, no Mesa),
# except fuzz_server_request, which links the server library (it never makes a GL context).
#  - with -DAOFIELD_FUZZ=ON (clang): libFuzzer executables, run by tests/fuzz/run-fuzzers
#    (scripts/test --fuzz SECONDS);
#  - otherwise: replay_<target> executables (the same code with a plain main) that the normal
#    and sanitized suites run on the seed corpora and on every crash found (regressions/).
set(AOFIELD_FUZZ_TARGETS fuzz_scene fuzz_runtime_field fuzz_field_exr fuzz_gbuffer_exr fuzz_runtime_decal fuzz_decal_exr)
foreach(t ${AOFIELD_FUZZ_TARGETS})
  if(AOFIELD_FUZZ)
    add_executable(${t} ${t}.cpp)
    target_link_libraries(${t} PRIVATE aofield_base)
    target_compile_options(${t} PRIVATE -fno-sanitize-recover=all)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    add_executable(replay_${t} ${t}.cpp replay_main.cpp)
    target_link_libraries(replay_${t} PRIVATE aofield_base)
    add_test(NAME fuzz_replay_${t}
             COMMAND replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    set_tests_properties(fuzz_replay_${t} PROPERTIES TIMEOUT 120)
  endif()
endforeach()
if(TARGET aofield_server)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
  set(t fuzz_server_request)
  if(AOFIELD_FUZZ)
    add_executable(${t} ${t}.cpp)
    target_compile_options(${t} PRIVATE -fno-sanitize-recover=all)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    add_executable(${t} ${t}.cpp replay_main.cpp)
    set_target_properties(${t} PROPERTIES OUTPUT_NAME replay_${t})
    add_test(NAME fuzz_replay_${t}
             COMMAND ${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    set_tests_properties(fuzz_replay_${t} PROPERTIES TIMEOUT 120)
  endif()
  target_link_libraries(${t} PRIVATE aofield_server PkgConfig::HTTPLIB)
  target_compile_definitions(${t} PRIVATE AOFIELD_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus")
  list(APPEND AOFIELD_FUZZ_TARGETS ${t})
endif()
if(AOFIELD_FUZZ)
  add_custom_target(fuzzers DEPENDS ${AOFIELD_FUZZ_TARGETS})
endif()
