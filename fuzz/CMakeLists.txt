# libFuzzer targets. They need clang: libFuzzer is part of clang's compiler-rt.
#
# Everything Tandem compiles in this build is instrumented through tandem_build_flags (coverage
# for libFuzzer plus ASan/UBSan), so the reader and writer under test report their own bugs and
# every executable of the build (the CLI too) still links. UBSan findings abort instead of
# printing and going on, so libFuzzer sees them as crashes. Asserts (TANDEM_ASSERT, Eigen's) stay
# on whatever the build type: -UNDEBUG comes after CMAKE_CXX_FLAGS_<CONFIG>'s -DNDEBUG.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "TANDEM_BUILD_FUZZERS needs clang (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}: "
                  "no fuzz targets")
  return()
endif()

target_compile_options(tandem_build_flags INTERFACE
  -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
  -fno-omit-frame-pointer -UNDEBUG)
target_link_options(tandem_build_flags INTERFACE -fsanitize=address,undefined)

# bvh_fuzz: ParseBvh on arbitrary bytes; a parsed clip must survive FormatBvh -> ParseBvh.
add_executable(bvh_fuzz bvh_fuzz.cpp)
target_link_libraries(bvh_fuzz PRIVATE tandem::io tandem::anim tandem::core tandem_build_flags)
target_compile_options(bvh_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(bvh_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

# model_fuzz: ModelFromJson on arbitrary bytes; a model that reads must round-trip and either be
# refused by Recognizer::Create or give answers in range.
add_executable(model_fuzz model_fuzz.cpp)
target_link_libraries(model_fuzz PRIVATE tandem::recognition tandem::core tandem_build_flags)
target_compile_options(model_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(model_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

# toml_fuzz: the scene, ACTIONS.toml / TEST.toml and body-mapping readers on arbitrary bytes.
add_executable(toml_fuzz toml_fuzz.cpp)
target_link_libraries(toml_fuzz PRIVATE tandem::io tandem::core tandem_build_flags)
target_compile_options(toml_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(toml_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

# cipc_fuzz: CipcModelFromJson on arbitrary bytes; a model that reads must hold the reader's
# promises and plan a few frames.
add_executable(cipc_fuzz cipc_fuzz.cpp)
target_link_libraries(cipc_fuzz PRIVATE tandem::cipc tandem::core tandem_build_flags)
target_compile_options(cipc_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(cipc_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

# protocol_fuzz: the live server's message readers (pose frames binary and JSON, hellos, control
# commands) on arbitrary bytes. protocol.cpp is pure (core, fmt and nlohmann only) and is compiled
# in directly: linking tandem::server would pull MuJoCo and Beast into the fuzz build.
if(TANDEM_BUILD_SERVER)
  add_executable(protocol_fuzz protocol_fuzz.cpp ${PROJECT_SOURCE_DIR}/src/server/protocol.cpp)
  target_link_libraries(protocol_fuzz PRIVATE tandem::core fmt::fmt nlohmann_json::nlohmann_json
                        tandem_build_flags)
  target_compile_options(protocol_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(protocol_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
endif()
