tandem_add_library(supervisor
  SOURCES blend.cpp supervisor.cpp
  PUBLIC_LIBS tandem::controllers tandem::control tandem::physics tandem::anim tandem::core
  PRIVATE_LIBS fmt::fmt)
