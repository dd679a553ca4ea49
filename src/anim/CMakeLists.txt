tandem_add_library(anim
  SOURCES skeleton.cpp motion.cpp kinematics.cpp sampling.cpp velocity.cpp heading.cpp
          body_model.cpp floor.cpp loop.cpp contacts.cpp ik.cpp retarget.cpp
          pose_index.cpp
  PUBLIC_LIBS tandem::core
  PRIVATE_LIBS fmt::fmt)
