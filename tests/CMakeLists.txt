find_package(GTest REQUIRED)
include(GoogleTest)

# pulsevs_add_test(NAME source... LIBS lib...)
function(pulsevs_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main pulsevs_warnings)
  target_compile_definitions(${name} PRIVATE PULSEVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             PULSEVS_BINARY="$<TARGET_FILE:pulsevs>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${name})
endfunction()

pulsevs_add_test(pose_test pose_test.cc LIBS pulsevs_core)
pulsevs_add_test(spill_buffer_test spill_buffer_test.cc LIBS pulsevs_core)
pulsevs_add_test(yaml_util_test yaml_util_test.cc LIBS pulsevs_io)
pulsevs_add_test(file_test file_test.cc LIBS pulsevs_io)
pulsevs_add_test(numeric_table_test numeric_table_test.cc LIBS pulsevs_io)
# Outputs as a set (io/output_set.h), and `pulsevs run` through it.
pulsevs_add_test(output_set_test output_set_test.cc LIBS pulsevs_io)
add_dependencies(output_set_test pulsevs)
pulsevs_add_test(mjcf_scan_test mjcf_scan_test.cc LIBS pulsevs_io)
pulsevs_add_test(process_test process_test.cc LIBS pulsevs_io)
pulsevs_add_test(schedule_test schedule_test.cc LIBS pulsevs_control)
pulsevs_add_test(gain_tuning_test gain_tuning_test.cc LIBS pulsevs_control)
pulsevs_add_test(servo_test servo_test.cc LIBS pulsevs_control)
pulsevs_add_test(visibility_test visibility_test.cc LIBS pulsevs_control)
pulsevs_add_test(ripple_test ripple_test.cc LIBS pulsevs_control)
pulsevs_add_test(band_rms_test band_rms_test.cc LIBS pulsevs_control)
pulsevs_add_test(experiment_test experiment_test.cc LIBS pulsevs_control)
pulsevs_add_test(scenario_test scenario_test.cc LIBS pulsevs_sim)
pulsevs_add_test(vary_test vary_test.cc LIBS pulsevs_studies)
pulsevs_add_test(settings_test settings_test.cc LIBS pulsevs_studies yaml-cpp)
pulsevs_add_test(table_vision_test table_vision_test.cc LIBS pulsevs_core)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
pulsevs_add_test(frame_log_test frame_log_test.cc LIBS pulsevs_sim)
pulsevs_add_test(loop_test loop_test.cc LIBS pulsevs_sim opencv_core opencv_imgproc)
pulsevs_add_test(lens_test lens_test.cc LIBS pulsevs_core opencv_core opencv_calib3d)
target_include_directories(loop_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(scenario_test pulsevs)

if(PULSEVS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(bench_control bench_control.cc)
  target_link_libraries(bench_control PRIVATE pulsevs_control benchmark::benchmark pulsevs_warnings)
  add_executable(bench_vision bench_vision.cc)
  target_link_libraries(bench_vision PRIVATE pulsevs_vision pulsevs_renderer pulsevs_io
                        benchmark::benchmark pulsevs_warnings)
endif()
pulsevs_add_test(vision_pose_test vision_pose_test.cc LIBS pulsevs_vision pulsevs_io)
pulsevs_add_test(pose_filter_test pose_filter_test.cc LIBS pulsevs_vision)

# Renderer (EGL headless; llvmpipe in CI). OpenCV only as an independent corner detector.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
pulsevs_add_test(renderer_test renderer_test.cc LIBS pulsevs_sim pulsevs_renderer pulsevs_io
                 opencv_core opencv_imgproc)
pulsevs_add_test(exposure_test exposure_test.cc LIBS pulsevs_sim pulsevs_renderer pulsevs_io)
pulsevs_add_test(target_io_test target_io_test.cc LIBS pulsevs_io)
target_compile_definitions(target_io_test PRIVATE
                           PULSEVS_GEN_TARGETS="$<TARGET_FILE:pulsevs_gen_targets>")
add_dependencies(target_io_test pulsevs_gen_targets)
find_package(nlohmann_json 3 REQUIRED)
pulsevs_add_test(cmd_render_test cmd_render_test.cc LIBS pulsevs_io nlohmann_json::nlohmann_json)
add_dependencies(cmd_render_test pulsevs)
if(PULSEVS_BUILD_BENCHMARKS)
  add_executable(bench_render bench_render.cc)
  target_link_libraries(bench_render PRIVATE pulsevs_renderer pulsevs_io benchmark::benchmark
                        pulsevs_warnings)
  target_compile_definitions(bench_render PRIVATE PULSEVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_executable(bench_exposure bench_exposure.cc)
  target_link_libraries(bench_exposure PRIVATE pulsevs_renderer pulsevs_io benchmark::benchmark
                        pulsevs_warnings)
  target_compile_definitions(bench_exposure PRIVATE PULSEVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
pulsevs_add_test(vision_detect_test vision_detect_test.cc LIBS pulsevs_sim pulsevs_vision
                 pulsevs_renderer pulsevs_io opencv_core opencv_imgproc)

# Sweeps: --jobs determinism, resume, shards through GNU parallel + merge, bad studies.
pulsevs_add_test(sweep_test sweep_test.cc LIBS pulsevs_core)
add_dependencies(sweep_test pulsevs)
# The worker pool in a process that has rendered (forked workers render; a live renderer refuses).
pulsevs_add_test(worker_pool_test worker_pool_test.cc LIBS pulsevs_studies)
# The visibility benchmark (issue 23): the pose sets, --jobs determinism, bad studies.
pulsevs_add_test(visibility_study_test visibility_study_test.cc LIBS pulsevs_studies)
add_dependencies(visibility_study_test pulsevs)
pulsevs_add_test(image_formation_test image_formation_test.cc LIBS pulsevs_renderer)
pulsevs_add_test(sensor_test sensor_test.cc LIBS pulsevs_renderer pulsevs_io)
add_test(NAME plot_scripts COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.sh
         $<TARGET_FILE:pulsevs> ${PROJECT_SOURCE_DIR})
set_tests_properties(plot_scripts PROPERTIES LABELS plot_scripts TIMEOUT 300)

# Hostile inputs of every class of issue 20 under time and address-space limits (not under
# the sanitizers, whose shadow memory needs terabytes of address space).
if(NOT PULSEVS_SANITIZE)
  add_test(NAME hostile_inputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hostile_test.sh
           $<TARGET_FILE:pulsevs> ${PROJECT_SOURCE_DIR})
  set_tests_properties(hostile_inputs PROPERTIES LABELS hostile_inputs TIMEOUT 600)
endif()

# The house rules: include direction, private third-party headers, short functions.
add_test(NAME structure COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/structure_test.sh
         ${PROJECT_SOURCE_DIR})
set_tests_properties(structure PROPERTIES LABELS structure)

# Robot in the loop: kinematics (KDL as oracle, tests only), dynamics, robot.yaml, eq. 22.
find_package(orocos_kdl REQUIRED)
pulsevs_add_test(robot_kinematics_test robot_kinematics_test.cc LIBS pulsevs_robot
                 ${orocos_kdl_LIBRARIES})
target_include_directories(robot_kinematics_test SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
pulsevs_add_test(robot_model_test robot_model_test.cc LIBS pulsevs_robot)
pulsevs_add_test(robot_dynamics_test robot_dynamics_test.cc LIBS pulsevs_robot)
pulsevs_add_test(friction_test friction_test.cc LIBS pulsevs_robot)
pulsevs_add_test(lugre_test lugre_test.cc LIBS pulsevs_sim)
pulsevs_add_test(elastic_joint_test elastic_joint_test.cc LIBS pulsevs_robot)
pulsevs_add_test(joint_law_test joint_law_test.cc LIBS pulsevs_control pulsevs_robot)
if(PULSEVS_BUILD_BENCHMARKS)
  add_executable(bench_robot bench_robot.cc)
  target_link_libraries(bench_robot PRIVATE pulsevs_robot pulsevs_control benchmark::benchmark
                        pulsevs_warnings)
  target_compile_definitions(bench_robot PRIVATE PULSEVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The launcher and its engine.
pulsevs_add_test(launcher_test launcher_test.cc LIBS ${CMAKE_DL_LIBS})
target_compile_definitions(launcher_test PRIVATE PULSEVS_ENGINE="$<TARGET_FILE:pulsevs_cli>")
target_include_directories(launcher_test PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(launcher_test pulsevs)

# The robot tests read robot.yaml through sim/ (sim/robot_file.h); the robot as the plant of
# the loop (sim/robot_plant.h) and the scenario's robot section.
foreach(t robot_kinematics_test robot_model_test robot_dynamics_test joint_law_test)
  target_link_libraries(${t} PRIVATE pulsevs_sim)
endforeach()
pulsevs_add_test(robot_plant_test robot_plant_test.cc LIBS pulsevs_sim)
# The PI drives: the key is the −3 dB bandwidth, gains tuned at the run's start (issue 21).
pulsevs_add_test(drive_test drive_test.cc LIBS pulsevs_sim)
# UR's command path (robot.drive.mode: speedj): ramp, latency, clamp, missed cycles, refusals.
pulsevs_add_test(speedj_test speedj_test.cc LIBS pulsevs_sim)
# Encoder quantization and the velocity estimate of the PI drive; hunting as a limit cycle.
pulsevs_add_test(encoder_test encoder_test.cc LIBS pulsevs_sim)
# The MJCF loaded from the bytes io::ScanMjcf read (MuJoCo's VFS), MuJoCo's messages.
pulsevs_add_test(robot_vfs_test robot_vfs_test.cc LIBS pulsevs_sim)
if(PULSEVS_BUILD_BENCHMARKS)
  target_link_libraries(bench_robot PRIVATE pulsevs_sim)
endif()

# The fuzz targets' entry functions on every input of tests/fuzz/{corpus,regressions}, and
# the ideal loop on every scenario of the corpus that loads (no NaN/inf).
pulsevs_add_test(fuzz_regressions_test fuzz_regressions_test.cc fuzz/fuzz_targets.cc
                 fuzz/fuzz_sim_targets.cc
                 LIBS pulsevs_studies pulsevs_io)

# pulsevs's renderer next to ViSP's vpImageSimulator (module visp_robot), for
# scripts/bench-visp.sh. Off by default: ViSP is not a dependency of pulsevs. ViSP 3.5's
# headers do not compile as C++20, so bench_visp_render.cc is also built as C++17 with
# PULSEVS_BENCH_VISP_SIDE (its ViSP half, behind a plain interface).
option(PULSEVS_BUILD_VISP_BENCH "Build the ViSP side-by-side render benchmark (needs libvisp-dev)"
       OFF)
if(PULSEVS_BUILD_VISP_BENCH)
  find_package(benchmark REQUIRED)
  # VISPConfig sets CMAKE_CXX_STANDARD to 17 and appends -fopenmp to CMAKE_CXX_FLAGS for
  # the whole directory: keep ours.
  foreach(v CMAKE_CXX_STANDARD CMAKE_CXX_STANDARD_REQUIRED CMAKE_CXX_EXTENSIONS CMAKE_CXX_FLAGS)
    set(pulsevs_saved_${v} "${${v}}")
  endforeach()
  find_package(VISP REQUIRED COMPONENTS core robot)
  foreach(v CMAKE_CXX_STANDARD CMAKE_CXX_STANDARD_REQUIRED CMAKE_CXX_EXTENSIONS CMAKE_CXX_FLAGS)
    set(${v} "${pulsevs_saved_${v}}")
  endforeach()
  add_library(bench_visp_render_visp OBJECT bench_visp_render.cc)
  set_target_properties(bench_visp_render_visp PROPERTIES CXX_STANDARD 17)
  target_compile_definitions(bench_visp_render_visp PRIVATE PULSEVS_BENCH_VISP_SIDE)
  target_include_directories(bench_visp_render_visp SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
  target_link_libraries(bench_visp_render_visp PRIVATE ${VISP_LIBRARIES} pulsevs_warnings)
  add_executable(bench_visp_render bench_visp_render.cc)
  target_link_libraries(bench_visp_render PRIVATE bench_visp_render_visp pulsevs_sim
                        pulsevs_renderer pulsevs_io ${VISP_LIBRARIES} benchmark::benchmark
                        pulsevs_warnings)
  target_compile_definitions(bench_visp_render PRIVATE PULSEVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The installable CMake package (cmake/Packaging.cmake): installed to a temporary prefix,
# examples/cpp built against it with find_package(pulsevs) and run (not in the sanitized tree,
# whose libraries need the sanitizer runtime).
if(NOT PULSEVS_SANITIZE)
  add_test(NAME package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh
           ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(package PROPERTIES LABELS package TIMEOUT 600)
endif()

# The Python module (python/, WORK IN PROGRESS): pytest against the CLI's files.
if(TARGET _pulsevs)
  add_test(NAME python COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
           ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python PROPERTIES LABELS python TIMEOUT 300 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PULSEVS_BINARY=$<TARGET_FILE:pulsevs>;PULSEVS_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  add_dependencies(_pulsevs pulsevs)
endif()
