tandem_add_library(models
  SOURCES cart_pendulum.cpp lqr.cpp balance.cpp
  PUBLIC_LIBS tandem::core
  PRIVATE_LIBS fmt::fmt)
