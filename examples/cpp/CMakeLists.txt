# A program built against an installed pulsevs:
#   cmake --install build --prefix P
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=P && cmake --build build-example
#   build-example/pulsevs_example
cmake_minimum_required(VERSION 3.22)
project(pulsevs_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(pulsevs 0.1 REQUIRED)
add_executable(pulsevs_example main.cc)
target_link_libraries(pulsevs_example PRIVATE pulsevs::sim)
