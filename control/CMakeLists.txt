# The controller: Eigen and core only (no OpenCV, EGL or Ceres here).
add_library(pulsevs_control time_base.cc pbvs.cc gain_tuning.cc schedule.cc plant.cc servo.cc
            ripple.cc experiment.cc band_rms.cc visibility.cc)
target_link_libraries(pulsevs_control PUBLIC pulsevs_core PRIVATE pulsevs_warnings)

# Eq. 22: camera twist -> joint velocities (robot in the loop).
target_sources(pulsevs_control PRIVATE joint_law.cc)
