tandem_add_library(recognition
  SOURCES features.cpp recognizer.cpp
  PUBLIC_LIBS tandem::anim tandem::core)
