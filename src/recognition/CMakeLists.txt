# nlohmann-json is private: the model is (de)serialized as text here, files stay in io/apps
tandem_add_library(recognition
  SOURCES features.cpp recognizer.cpp evaluation.cpp model_json.cpp dtw.cpp example_clock.cpp
  PUBLIC_LIBS tandem::anim tandem::core
  PRIVATE_LIBS nlohmann_json::nlohmann_json)
