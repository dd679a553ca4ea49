tandem_add_library(cipc
  SOURCES capture.cpp interaction.cpp cipc.cpp fit.cpp synth.cpp motion_map.cpp model_file.cpp
  PUBLIC_LIBS tandem::models tandem::anim tandem::core
  PRIVATE_LIBS Ceres::ceres fmt::fmt nlohmann_json::nlohmann_json)
