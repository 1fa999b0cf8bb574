# io/ — files: YAML access with its error messages, atomic writes, one PNG codec (libpng),
# camera and target files. Depends on core only.
find_package(yaml-cpp REQUIRED)
find_package(PNG REQUIRED)
add_library(pulsevs_io file.cc output_set.cc process.cc yaml_util.cc camera_io.cc png_io.cc
            target_io.cc mjcf_scan.cc numeric_table.cc)
target_link_libraries(pulsevs_io PUBLIC pulsevs_core yaml-cpp PRIVATE PNG::PNG pulsevs_warnings)
target_compile_definitions(pulsevs_io PRIVATE PULSEVS_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
