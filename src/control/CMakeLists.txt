tandem_add_library(control
  SOURCES saturation.cpp cartesian_servo.cpp joint_tracker.cpp stable_pd.cpp support.cpp support_routing.cpp
          kd_controller.cpp hit_response.cpp simulation.cpp ls_compositor.cpp ls_policy.cpp
          ls_stream.cpp
  PUBLIC_LIBS tandem::physics tandem::anim tandem::core
  PRIVATE_LIBS fmt::fmt)
