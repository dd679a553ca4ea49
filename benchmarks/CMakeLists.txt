# Google Benchmark targets. bvh_bench compares the BVH reader with assimp's BVH importer on the
# shared capture files (found through the tests' one helper) and times writing and FK.
find_package(benchmark REQUIRED)
find_package(assimp REQUIRED)

add_executable(bvh_bench bvh_bench.cpp ${PROJECT_SOURCE_DIR}/tests/support/mocap_data.cpp)
target_include_directories(bvh_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(bvh_bench PRIVATE TANDEM_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
target_link_libraries(bvh_bench PRIVATE tandem::io tandem::anim tandem::core benchmark::benchmark
                      assimp::assimp fmt::fmt tandem_build_flags)

# physics_bench: raw mj_step of our generated model and of the control suite's CMU humanoid
# (../shared/anchors, modified at run time) against the whole KD pipeline, scaling with the
# number of characters, and independent worlds on all cores. It includes MuJoCo directly for the
# raw steps (benchmarks sit outside the library layering).
find_package(Threads REQUIRED)
add_executable(physics_bench physics_bench.cpp ${PROJECT_SOURCE_DIR}/tests/support/mocap_data.cpp)
target_include_directories(physics_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(physics_bench PRIVATE TANDEM_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
target_link_libraries(physics_bench PRIVATE tandem::control tandem::physics tandem::io tandem::anim
                      tandem::core benchmark::benchmark mujoco::mujoco fmt::fmt Threads::Threads
                      tandem_build_flags)

# recognition_bench: per-frame cost of the PCA recognizer and the DTW baseline (10 and 11 actions), and
# of LS composition + pose repair.
add_executable(recognition_bench recognition_bench.cpp ${PROJECT_SOURCE_DIR}/tests/support/mocap_data.cpp)
target_include_directories(recognition_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(recognition_bench PRIVATE TANDEM_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
target_link_libraries(recognition_bench PRIVATE tandem::recognition tandem::control tandem::io
                      benchmark::benchmark
                      tandem_build_flags)
# recognition_validation: how the recognizer's threshold constants were chosen on training data
# only (leave-one-negative-clip-out, mirrored takes; docs/recognition.md). Not a benchmark.
add_executable(recognition_validation recognition_validation.cpp
               ${PROJECT_SOURCE_DIR}/tests/support/mocap_data.cpp)
target_include_directories(recognition_validation PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(recognition_validation PRIVATE
                           TANDEM_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
target_link_libraries(recognition_validation PRIVATE tandem::recognition tandem::io
                      tandem_build_flags)
# server_bench: the live server on loopback, 4 performers and 16 viewers (docs/performance.md).
if(TANDEM_BUILD_SERVER)
  find_package(GTest REQUIRED)  # the tests' scene helper reports through gtest
  add_executable(server_bench server_bench.cpp ${PROJECT_SOURCE_DIR}/tests/support/mocap_data.cpp)
  target_include_directories(server_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support
                             ${PROJECT_SOURCE_DIR}/tests/server)
  target_compile_definitions(server_bench PRIVATE TANDEM_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
  target_link_libraries(server_bench PRIVATE tandem::server tandem::io
                        Boost::headers Threads::Threads fmt::fmt GTest::gtest tandem_build_flags)
endif()

# cipc_bench: CIPC synthesis per frame for both characters (issue 6 budget: <= 1 ms).
add_executable(cipc_bench cipc_bench.cpp ${PROJECT_SOURCE_DIR}/tests/support/mocap_data.cpp)
target_include_directories(cipc_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(cipc_bench PRIVATE TANDEM_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
target_link_libraries(cipc_bench PRIVATE tandem::cipc tandem::io benchmark::benchmark
                      tandem_build_flags)

# similarity_bench: the nearest frame of a 10 000-frame library by Eq. 1's similarity, PoseIndex
# against the linear scan (budget: <= 50 us per query).
add_executable(similarity_bench similarity_bench.cpp)
target_link_libraries(similarity_bench PRIVATE tandem::anim tandem::core benchmark::benchmark
                      tandem_build_flags)

# supervisor_bench: the supervisor per control tick with 10 controllers (budget <= 5 us) and one
# supervised character's step against the plain KD pipeline's (budget <= 1.3x).
add_executable(supervisor_bench supervisor_bench.cpp ${PROJECT_SOURCE_DIR}/tests/support/mocap_data.cpp)
target_include_directories(supervisor_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(supervisor_bench PRIVATE TANDEM_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
target_link_libraries(supervisor_bench PRIVATE tandem::supervisor tandem::controllers tandem::io
                      benchmark::benchmark tandem_build_flags)
