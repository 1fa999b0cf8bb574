# The `pulsevs` Python module (pybind11, Debian's pybind11-dev), for Debian's python3: built
# into build/python/pulsevs (PYTHONPATH=build/python). Not in the sanitized tree (the module
# would need the sanitizer runtime preloaded into python3). WORK IN PROGRESS (issue 24).
if(PULSEVS_SANITIZE)
  return()
endif()
if(EXISTS /usr/bin/python3 AND NOT DEFINED PYTHON_EXECUTABLE)
  set(PYTHON_EXECUTABLE /usr/bin/python3)
endif()
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found: the Python module is not built")
  return()
endif()
pybind11_add_module(_pulsevs module.cc)
target_link_libraries(_pulsevs PRIVATE pulsevs_sim)
set(PULSEVS_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/pulsevs)
set_target_properties(_pulsevs PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PULSEVS_PYTHON_DIR})
configure_file(pulsevs/__init__.py ${PULSEVS_PYTHON_DIR}/__init__.py COPYONLY)
