# The `pulsevs` command line. bin/pulsevs is a small launcher (main.cc: CLI11 only) that
# answers `pulsevs --help` from the command table and otherwise loads the engine,
# lib/libpulsevs_cli.so: cli.cc and one thin cmd_<name>.cc per command (parse the
# arguments, call sim/, print), with OpenCV, Ceres, assimp, EGL and MuJoCo behind it.
find_package(CLI11 REQUIRED)
add_library(pulsevs_cli MODULE cli.cc cmd_table.cc cmd_run.cc cmd_bench_loop.cc cmd_render.cc
            cmd_bench.cc cmd_pose_study.cc cmd_bench_vision.cc cmd_sweep.cc cmd_vary.cc cmd_keys.cc
            cmd_visibility.cc)
target_link_libraries(pulsevs_cli PRIVATE pulsevs_studies CLI11::CLI11 pulsevs_warnings)
set_target_properties(pulsevs_cli PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_executable(pulsevs main.cc)
target_link_libraries(pulsevs PRIVATE CLI11::CLI11 ${CMAKE_DL_LIBS} pulsevs_warnings)
target_include_directories(pulsevs PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(pulsevs pulsevs_cli)  # building the command builds its engine

# Writes assets/targets/* from one description each: pulsevs_gen_targets assets/targets
add_executable(pulsevs_gen_targets gen_targets.cc)
target_link_libraries(pulsevs_gen_targets PRIVATE pulsevs_io pulsevs_warnings)
