# The robot in the loop: DH kinematics, IK, MuJoCo dynamics with drives and friction.
# Depends on core only; MuJoCo and yaml-cpp are private (no MuJoCo types in the headers).
find_package(mujoco REQUIRED)
find_package(yaml-cpp REQUIRED)
add_library(pulsevs_robot kinematics.cc friction.cc arm_model.cc arm.cc yaml_reader.cc)
add_library(pulsevs::robot ALIAS pulsevs_robot)
target_link_libraries(pulsevs_robot PUBLIC pulsevs_core PRIVATE mujoco::mujoco yaml-cpp
                      pulsevs_warnings)
