# The `pulsevs` Python module (pybind11, Debian's pybind11-dev), for Debian's python3: built
# into build/python/pulsevs (PYTHONPATH=build/python). Not in the sanitized tree (the module
# would need the sanitizer runtime preloaded into python3).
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
pybind11_add_module(_pulsevs module.cc bind_run.cc bind_parts.cc bind_studies.cc)
target_include_directories(_pulsevs PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(_pulsevs PRIVATE pulsevs_studies pulsevs_sim pulsevs_warnings)
set(PULSEVS_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/pulsevs)
set_target_properties(_pulsevs PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PULSEVS_PYTHON_DIR})
# The package's Python files and stubs, copied beside the extension.
file(GLOB PULSEVS_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pulsevs/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/pulsevs/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/pulsevs/py.typed)
foreach(f IN LISTS PULSEVS_PYTHON_FILES)
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${PULSEVS_PYTHON_DIR}/${name} COPYONLY)
endforeach()
