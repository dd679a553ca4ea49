# The only module that includes <mujoco/mujoco.h>.
tandem_add_library(physics
  SOURCES world.cpp mjcf.cpp kinematic_state.cpp
  PUBLIC_LIBS tandem::anim tandem::core
  PRIVATE_LIBS mujoco::mujoco fmt::fmt)
