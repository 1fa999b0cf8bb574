# The `pulsevs` command line: main.cc and one thin cmd_<name>.cc per command (parse the
# arguments, call sim/, print). Each command registers itself in main.cc.
find_package(CLI11 REQUIRED)
add_executable(pulsevs main.cc cmd_table.cc cmd_run.cc cmd_bench_loop.cc cmd_render.cc
               cmd_bench.cc cmd_pose_study.cc cmd_bench_vision.cc cmd_sweep.cc)
target_link_libraries(pulsevs PRIVATE pulsevs_sim CLI11::CLI11 pulsevs_warnings)

# Writes assets/targets/* from one description each: pulsevs_gen_targets assets/targets
add_executable(pulsevs_gen_targets gen_targets.cc)
target_link_libraries(pulsevs_gen_targets PRIVATE pulsevs_io pulsevs_warnings)
