# vision/ — image -> pose: detection (OpenCV), IPPE + Ceres refinement, covariance.
# Depends on core only; OpenCV and Ceres stay out of the public headers.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d)
find_package(Ceres 2.1 REQUIRED)

add_library(pulsevs_vision pose_estimator.cc pose_filter.cc pose_study.cc detector.cc
                          pipeline.cc)
add_library(pulsevs::vision ALIAS pulsevs_vision)
target_link_libraries(pulsevs_vision PUBLIC pulsevs_core
                      PRIVATE ${OpenCV_LIBS} Ceres::ceres pulsevs_warnings)
target_include_directories(pulsevs_vision SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
