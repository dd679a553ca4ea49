tandem_add_library(controllers
  SOURCES pose_features.cpp clip_controller.cpp motion_controller.cpp registry.cpp balance.cpp protective.cpp reflex.cpp stand.cpp
  PUBLIC_LIBS tandem::control tandem::physics tandem::anim tandem::core
  PRIVATE_LIBS fmt::fmt)
