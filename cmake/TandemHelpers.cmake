# Shared build settings and the one-line helpers every module uses.

add_library(tandem_build_flags INTERFACE)
# -Wmissing-field-initializers fires on designated initializers that rely on default member
# initializers, the style the codebase uses for specs and jobs.
target_compile_options(tandem_build_flags INTERFACE -Wall -Wextra -Wpedantic
                       -Wno-missing-field-initializers)
# Debian's Ceres is a static libceres.a built without sanitizers, so its out-of-line copies of
# Eigen's allocators use plain malloc/free. Under AddressSanitizer Eigen would switch our copies
# to its handmade allocator (it does not trust ASan's malloc alignment), and whichever copy the
# linker keeps can then free what the other allocated. One rule for every object keeps them the
# same; glibc's malloc (and ASan's) returns 16-byte-aligned blocks on the platforms we build on,
# and Eigen asserts it in debug builds.
target_compile_definitions(tandem_build_flags INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
if(TANDEM_WARNINGS_AS_ERRORS)
  target_compile_options(tandem_build_flags INTERFACE -Werror)
endif()
if(TANDEM_SANITIZE)
  target_compile_options(tandem_build_flags INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(tandem_build_flags INTERFACE -fsanitize=address,undefined)
endif()

# tandem_add_library(<module> SOURCES ... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
# Creates tandem_<module> with alias tandem::<module>; public headers live in include/tandem/<module>/.
function(tandem_add_library module)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(tandem_${module} ${ARG_SOURCES})
  add_library(tandem::${module} ALIAS tandem_${module})
  target_include_directories(tandem_${module} PUBLIC ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(tandem_${module} PUBLIC ${ARG_PUBLIC_LIBS} PRIVATE ${ARG_PRIVATE_LIBS}
                        tandem_build_flags)
endfunction()

# tandem_add_test(<name> SOURCES ... LIBS ...): one GoogleTest executable registered with ctest.
function(tandem_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} tandem_test_support GTest::gtest_main
                        tandem_build_flags)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "TANDEM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()
