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

# A libFuzzer executable: tandem_add_fuzzer(NAME SOURCES a.cpp ... LIBS lib ...). The fuzzer's
# own main and the sanitizers link into it; what it tests is instrumented by tandem_build_flags.
function(tandem_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} tandem_build_flags)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

# bvh_fuzz: ParseBvh on arbitrary bytes; a parsed clip must survive FormatBvh -> ParseBvh.
tandem_add_fuzzer(bvh_fuzz SOURCES bvh_fuzz.cpp LIBS tandem::io tandem::anim tandem::core)

# model_fuzz: ModelFromJson on arbitrary bytes; a model that reads must round-trip and either be
# refused by Recognizer::Create or give answers in range.
tandem_add_fuzzer(model_fuzz SOURCES model_fuzz.cpp LIBS tandem::recognition tandem::core)

# toml_fuzz: the scene, ACTIONS.toml / TEST.toml and body-mapping readers on arbitrary bytes.
tandem_add_fuzzer(toml_fuzz SOURCES toml_fuzz.cpp LIBS tandem::io tandem::core)

# cipc_fuzz: CipcModelFromJson on arbitrary bytes; a model that reads must hold the reader's
# promises and plan a few frames.
tandem_add_fuzzer(cipc_fuzz SOURCES cipc_fuzz.cpp LIBS tandem::cipc tandem::core)

# protocol_fuzz: the live server's message readers (pose frames binary and JSON, hellos, control
# commands) on arbitrary bytes. protocol.cpp is pure (core, fmt and nlohmann only) and is compiled
# in directly: linking tandem::server would pull MuJoCo and Beast into the fuzz build.
if(TANDEM_BUILD_SERVER)
  tandem_add_fuzzer(protocol_fuzz
    SOURCES protocol_fuzz.cpp ${PROJECT_SOURCE_DIR}/src/server/protocol.cpp
    LIBS tandem::core fmt::fmt nlohmann_json::nlohmann_json)
endif()
