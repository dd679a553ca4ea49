# The web viewer, bundled from npm packages (three.js, esbuild; viewer/package-lock.json) into
# ${PROJECT_BINARY_DIR}/viewer/dist, which `tandem serve` serves and `tandem run` inlines into
# replay.html. `make deps` runs `npm ci` here; without node_modules the viewer is skipped.
find_program(TANDEM_NODE node)
set(viewer_dist ${PROJECT_BINARY_DIR}/viewer/dist)
if(TANDEM_NODE AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/esbuild)
  add_custom_command(
    OUTPUT ${viewer_dist}/viewer.js ${viewer_dist}/index.html
    COMMAND ${TANDEM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${viewer_dist}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${CMAKE_CURRENT_SOURCE_DIR}/index.html
            ${CMAKE_CURRENT_SOURCE_DIR}/src/main.js ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
    COMMENT "Bundling the web viewer (three.js)")
  add_custom_target(tandem_viewer ALL DEPENDS ${viewer_dist}/viewer.js ${viewer_dist}/index.html)
  add_dependencies(tandem tandem_viewer)
else()
  message(WARNING "viewer: node or viewer/node_modules missing (run `make deps`); "
                  "tandem serve will have no web viewer")
endif()
