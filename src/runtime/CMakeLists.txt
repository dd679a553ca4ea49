# A scene file made into a running simulation (architecture.md): shared by the CLI and the server.
tandem_add_library(runtime
  SOURCES character.cpp scene_setup.cpp
  PUBLIC_LIBS tandem::supervisor tandem::controllers tandem::recognition tandem::control
              tandem::physics tandem::io tandem::anim tandem::core
  PRIVATE_LIBS fmt::fmt)
