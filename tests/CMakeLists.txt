# Tests that drive the aofield executable end to end.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
function(aofield_cli_test name script)
  add_test(NAME ${name} COMMAND ${Python3_EXECUTABLE} -m unittest -v ${script}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/cli)
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "AOFIELD=$<TARGET_FILE:aofield>;AOFIELD_SOURCE_DIR=${PROJECT_SOURCE_DIR};AOFIELD_SHARED_DIR=${AOFIELD_SHARED_DIR}"
    TIMEOUT 900)
endfunction()
aofield_cli_test(cli_bake test_bake_cli)
aofield_cli_test(cli_apply test_apply_cli)
aofield_cli_test(cli_decal test_decal_cli)
aofield_cli_test(cli_spu test_spu_cli)
aofield_cli_test(cli_real_models test_real_models)
aofield_cli_test(cli_server_api test_server_api)
aofield_cli_test(cli_server_load test_server_load)
aofield_cli_test(cli_server_recovery test_server_recovery)
aofield_cli_test(cli_shard test_shard)
# The sources agree with the committed .clang-format.
add_test(NAME format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format ${PROJECT_SOURCE_DIR})
add_subdirectory(fuzz)
add_subdirectory(stability)
