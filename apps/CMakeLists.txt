add_executable(tandem main.cpp cmd_info.cpp cmd_convert.cpp cmd_model.cpp cmd_run.cpp character.cpp
               cmd_recognize.cpp)
target_link_libraries(tandem PRIVATE tandem::runtime tandem::supervisor tandem::controllers tandem::recognition tandem::control tandem::physics tandem::io tandem::anim tandem::core CLI11::CLI11
                      nlohmann_json::nlohmann_json fmt::fmt tandem_build_flags)
target_include_directories(tandem PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# tandem cipc (issue 6)
target_sources(tandem PRIVATE cmd_cipc.cpp cmd_cipc_synth.cpp)
target_link_libraries(tandem PRIVATE tandem::cipc)

# tandem serve / perform: the live server and a streaming performer (Beast in cmd_perform only)
if(TANDEM_BUILD_SERVER)
  target_sources(tandem PRIVATE cmd_serve.cpp cmd_perform.cpp cipc_live.cpp)
  target_link_libraries(tandem PRIVATE tandem::server Boost::headers Threads::Threads)
  target_compile_definitions(tandem PRIVATE TANDEM_WITH_SERVER
                             TANDEM_VIEWER_DIR="${PROJECT_BINARY_DIR}/viewer/dist")
endif()
