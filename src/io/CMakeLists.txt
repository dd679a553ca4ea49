tandem_add_library(io
  SOURCES file.cpp bvh_read.cpp bvh_write.cpp gltf_export.cpp body_mapping.cpp scene.cpp clip_sets.cpp
          example_constraints.cpp toml_reader.cpp
  PUBLIC_LIBS tandem::anim tandem::core
  PRIVATE_LIBS fmt::fmt TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
