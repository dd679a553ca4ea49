# Google Benchmark targets. bvh_bench compares the BVH reader with assimp's BVH importer on the
# shared capture files (found through the tests' one helper) and times writing and FK.
find_package(benchmark REQUIRED)
find_package(assimp REQUIRED)

add_executable(bvh_bench bvh_bench.cpp ${PROJECT_SOURCE_DIR}/tests/support/mocap_data.cpp)
target_include_directories(bvh_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(bvh_bench PRIVATE TANDEM_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
target_link_libraries(bvh_bench PRIVATE tandem::io tandem::anim tandem::core benchmark::benchmark
                      assimp::assimp fmt::fmt tandem_build_flags)
