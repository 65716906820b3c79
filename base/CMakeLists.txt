# aofield_base: what every stage shares: scene loading (glTF), the field and manifest file
# formats, hashing, atomic output files.
find_package(OpenSSL REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(draco REQUIRED)

add_library(aofield_base STATIC
  atomic_file.cpp camera.cpp decal.cpp decal_exr.cpp field.cpp field_exr.cpp gbuffer.cpp hash.cpp manifest.cpp occlusion.cpp
  gltf_container.cpp gltf_draco.cpp gltf_meshopt.cpp scene.cpp tinygltf_impl.cpp
  shapes.cpp triangle_mesh.cpp)
target_include_directories(aofield_base PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(aofield_base PUBLIC AOFIELD_VERSION="${PROJECT_VERSION}")
target_link_libraries(aofield_base PUBLIC glm::glm nlohmann_json::nlohmann_json OpenEXR::OpenEXR
                      PRIVATE OpenSSL::Crypto draco::draco meshoptimizer::meshoptimizer PkgConfig::STB squish::squish Threads::Threads)

add_executable(base_tests atomic_file_test.cpp decal_test.cpp field_test.cpp gltf_draco_test.cpp gltf_meshopt_test.cpp occlusion_test.cpp
               scene_instancing_test.cpp scene_posing_test.cpp scene_test.cpp)
target_link_libraries(base_tests PRIVATE aofield_base draco::draco meshoptimizer::meshoptimizer GTest::gtest_main)
target_compile_definitions(base_tests PRIVATE AOFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(base_tests DISCOVERY_TIMEOUT 60)
