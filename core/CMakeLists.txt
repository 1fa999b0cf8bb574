add_library(pulsevs_core pose.cc camera.cc target.cc settings.cc spill_buffer.cc lens.cc sensor.cc)
add_library(pulsevs::core ALIAS pulsevs_core)
target_include_directories(pulsevs_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(pulsevs_core PUBLIC Eigen3::Eigen PRIVATE pulsevs_warnings)
