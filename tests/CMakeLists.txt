include(GoogleTest)

add_library(tandem_test_support STATIC support/mocap_data.cpp support/cli_run.cpp)
target_include_directories(tandem_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(tandem_test_support PRIVATE
  TANDEM_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
target_link_libraries(tandem_test_support PRIVATE tandem_build_flags)

tandem_add_test(core_test SOURCES core/math_test.cpp core/error_test.cpp LIBS tandem::core)
tandem_add_test(anim_test
  SOURCES anim/kinematics_test.cpp anim/sampling_test.cpp anim/velocity_test.cpp
          anim/heading_test.cpp anim/body_model_test.cpp anim/contacts_test.cpp anim/ik_test.cpp
          anim/floor_test.cpp anim/pose_index_test.cpp
  LIBS tandem::anim tandem::io)
tandem_add_test(io_test
  SOURCES io/bvh_read_test.cpp io/bvh_malformed_test.cpp io/bvh_roundtrip_test.cpp
          io/mocap_files_test.cpp io/gltf_export_test.cpp io/scene_test.cpp io/clip_sets_test.cpp
  LIBS tandem::io fmt::fmt TinyGLTF::TinyGLTF)

tandem_add_test(apps_test SOURCES apps/cli_test.cpp
  LIBS tandem::io nlohmann_json::nlohmann_json)
target_compile_definitions(apps_test PRIVATE TANDEM_CLI_PATH="$<TARGET_FILE:tandem>")
add_dependencies(apps_test tandem)

# Every public header compiles on its own (nothing it needs comes from an earlier include).
file(GLOB_RECURSE tandem_public_headers RELATIVE ${PROJECT_SOURCE_DIR}/include
     ${PROJECT_SOURCE_DIR}/include/tandem/*.h)
set(header_check_sources)
foreach(header ${tandem_public_headers})
  string(MAKE_C_IDENTIFIER ${header} header_id)
  set(tu ${CMAKE_CURRENT_BINARY_DIR}/header_check/${header_id}.cpp)
  file(CONFIGURE OUTPUT ${tu} CONTENT "#include \"${header}\"\n")
  list(APPEND header_check_sources ${tu})
endforeach()
add_library(tandem_header_check OBJECT ${header_check_sources})
target_link_libraries(tandem_header_check PRIVATE tandem::io tandem_build_flags)

# Modules include only the modules below them (architecture.md's dependency table).
add_test(NAME module_layering
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.sh ${PROJECT_SOURCE_DIR})

tandem_add_test(physics_test SOURCES physics/world_test.cpp
  LIBS tandem::physics tandem::io)
tandem_add_test(control_test SOURCES control/saturation_test.cpp control/cartesian_servo_test.cpp control/joint_tracker_test.cpp control/stable_pd_test.cpp control/support_test.cpp control/hit_response_test.cpp control/ls_compositor_test.cpp LIBS tandem::control)

# The physics/KD acceptance figures on whole captures (the slowest suite: a few minutes).
tandem_add_test(control_acceptance_test SOURCES control/acceptance_test.cpp
  LIBS tandem::control tandem::io)

tandem_add_test(models_test SOURCES models/cart_pendulum_test.cpp models/lqr_test.cpp
  LIBS tandem::models)

tandem_add_test(cipc_test SOURCES cipc/cipc_test.cpp cipc/capture_test.cpp cipc/fit_test.cpp
          cipc/synth_test.cpp cipc/motion_map_test.cpp cipc/model_file_test.cpp
  LIBS tandem::cipc tandem::io nlohmann_json::nlohmann_json)

tandem_add_test(cipc_cli_test SOURCES apps/cipc_cli_test.cpp LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(cipc_cli_test PRIVATE TANDEM_CLI_PATH="$<TARGET_FILE:tandem>")
add_dependencies(cipc_cli_test tandem)

tandem_add_test(recognition_test
  SOURCES recognition/features_test.cpp recognition/recognizer_test.cpp
          recognition/evaluation_test.cpp recognition/model_json_test.cpp
          recognition/example_clock_test.cpp
  LIBS tandem::recognition tandem::io nlohmann_json::nlohmann_json)

# tandem recognize end to end, and issue 5's acceptance figures (bounds in docs/recognition.md)
tandem_add_test(recognize_cli_test SOURCES apps/recognize_cli_test.cpp
  LIBS nlohmann_json::nlohmann_json)
target_compile_definitions(recognize_cli_test PRIVATE TANDEM_CLI_PATH="$<TARGET_FILE:tandem>")
add_dependencies(recognize_cli_test tandem)

# the LS compositor and pose repair on a capture: standing performer, hanging character
tandem_add_test(ls_scenario_test SOURCES control/ls_scenario_test.cpp control/ls_policy_test.cpp
          control/ls_stream_test.cpp
  LIBS tandem::control tandem::recognition tandem::io)

# The live server: protocol and live world without sockets, then a Beast client against a server
# on an ephemeral loopback port (robustness cases of issue 4).
if(TANDEM_BUILD_SERVER)
  tandem_add_test(server_test
    SOURCES server/protocol_test.cpp server/live_world_test.cpp server/server_test.cpp
    LIBS tandem::server tandem::io Boost::headers nlohmann_json::nlohmann_json fmt::fmt)
endif()

# The web viewer in headless Debian chromium (viewer/test/browser_test.mjs, playwright-core):
# live page against `tandem serve`, then the replay.html of a short `tandem run` from file:// (of
# hang_follow.toml, whose LS policy the replay shows), and that of bump.toml, whose controller
# switches it marks over the scrubber.
# Screenshots go to test-artifacts/viewer/.
if(TANDEM_BUILD_SERVER AND TARGET tandem_viewer)
  set(viewer_artifacts ${CMAKE_BINARY_DIR}/test-artifacts/viewer)
  add_test(NAME viewer_replay_run
           COMMAND tandem run ${PROJECT_SOURCE_DIR}/examples/hang_follow.toml
                   -o ${viewer_artifacts}/run --duration 3 --quiet)
  set_tests_properties(viewer_replay_run PROPERTIES FIXTURES_SETUP viewer_replay)
  add_test(NAME viewer_replay_supervised_run
           COMMAND tandem run ${PROJECT_SOURCE_DIR}/examples/bump.toml
                   -o ${viewer_artifacts}/bump --quiet)
  set_tests_properties(viewer_replay_supervised_run PROPERTIES FIXTURES_SETUP viewer_replay)
  add_test(NAME viewer_browser
           COMMAND ${TANDEM_NODE} ${PROJECT_SOURCE_DIR}/viewer/test/browser_test.mjs
                   $<TARGET_FILE:tandem> ${PROJECT_SOURCE_DIR}/examples/ball_hit.toml
                   ${viewer_artifacts} ${viewer_artifacts}/run/replay.html
                   ${viewer_artifacts}/bump/replay.html)
  set_tests_properties(viewer_browser PROPERTIES FIXTURES_REQUIRED viewer_replay TIMEOUT 120)
endif()
if(TANDEM_BUILD_SERVER)
  tandem_add_test(serve_cli_test SOURCES server/serve_cli_test.cpp
    LIBS tandem::core Boost::headers nlohmann_json::nlohmann_json)
  target_compile_definitions(serve_cli_test PRIVATE TANDEM_CLI_PATH="$<TARGET_FILE:tandem>")
  add_dependencies(serve_cli_test tandem)
endif()

# The second paper's controllers and supervisor on the project's own walk (small scenes, a few
# seconds each).
tandem_add_test(supervisor_test
  SOURCES controllers/controllers_test.cpp supervisor/supervisor_test.cpp
  LIBS tandem::supervisor tandem::controllers tandem::io)

# Issue 16's trip statistics on a few randomized variants of examples/trip.toml (the full 20 are
# `python3 tools/trip_variants.py build/release/apps/tandem`, figures in docs/supervisor.md).
add_test(NAME trip_variants
         COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/trip_variants.py $<TARGET_FILE:tandem>
                 --variants 3 --require 0.9 --out ${CMAKE_BINARY_DIR}/test-artifacts/trips)
set_tests_properties(trip_variants PROPERTIES TIMEOUT 600)
