tandem_add_library(anim
  SOURCES skeleton.cpp motion.cpp kinematics.cpp sampling.cpp velocity.cpp heading.cpp
  PUBLIC_LIBS tandem::core)
