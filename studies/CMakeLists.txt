# studies/ — the study back-ends over the simulation: sweeps (grid, worker pool, parts,
# resume, merge), vary, the paper tables (ideal and through images), the rendered pose
# study and the bench back-ends. Uses sim/; the command line (tools/) calls it.
find_package(nlohmann_json 3 REQUIRED)
add_library(pulsevs_studies sweep.cc sweep_study.cc sweep_output.cc worker_pool.cc vary.cc
            table.cc table_vision.cc rendered_pose_study.cc bench.cc keys.cc visibility_study.cc)
add_library(pulsevs::studies ALIAS pulsevs_studies)
target_link_libraries(pulsevs_studies PUBLIC pulsevs_sim nlohmann_json::nlohmann_json
                      PRIVATE pulsevs_warnings)
