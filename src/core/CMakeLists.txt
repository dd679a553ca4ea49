tandem_add_library(core
  SOURCES error.cpp assert.cpp math.cpp
  PUBLIC_LIBS Eigen3::Eigen
  PRIVATE_LIBS fmt::fmt)
