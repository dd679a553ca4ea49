# Beast and Asio are header-only in Boost 1.74 and stay inside server.cpp (pimpl), so only this
# one translation unit pays their compile time.
tandem_add_library(server
  SOURCES protocol.cpp state_json.cpp live_world.cpp replay.cpp server.cpp
  PUBLIC_LIBS tandem::runtime tandem::control tandem::recognition tandem::physics tandem::anim tandem::core
  PRIVATE_LIBS tandem::io Boost::headers Threads::Threads fmt::fmt nlohmann_json::nlohmann_json)
