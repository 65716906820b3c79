# aofield_server: the bake server (`aofield serve`), its client (`aofield bake --server`),
# and sharding a bake over machines (`aofield bake --shard K/N`, `--merge`).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(aofield_server STATIC
  auth.cpp bake_request.cpp bake_server.cpp cached_field.cpp field_cache.cpp gltf_uris.cpp http_api.cpp job.cpp
  job_input.cpp journal.cpp listen_address.cpp local_bake.cpp metrics.cpp object_glb.cpp
  remote_bake.cpp scene_root.cpp scheduler.cpp shard.cpp shard_merge.cpp)
target_link_libraries(aofield_server PUBLIC aofield_bake PRIVATE PkgConfig::HTTPLIB Threads::Threads)

add_executable(server_tests listen_address_test.cpp bake_request_test.cpp scene_root_test.cpp
  journal_test.cpp shard_test.cpp auth_test.cpp field_cache_test.cpp)
target_link_libraries(server_tests PRIVATE aofield_server GTest::gtest_main)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60)
