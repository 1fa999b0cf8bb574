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

# `cmake --install`: the package under P/lib/python3/dist-packages/pulsevs (not LIBDIR: with
# the prefix /usr that is multiarch, off sys.path) (PYTHONPATH=that
# folder's parent), finding the installed assets relative to itself (_install.py), so the
# prefix can be moved.
include(GNUInstallDirs)
set(PULSEVS_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "where cmake --install puts the Python package, relative to the prefix (Debian's layout)")
set(PULSEVS_INSTALL_PYTHON ${PULSEVS_PYTHON_INSTALL_DIR}/pulsevs)
file(RELATIVE_PATH PULSEVS_PYTHON_TO_ASSETS ${CMAKE_INSTALL_PREFIX}/${PULSEVS_INSTALL_PYTHON}
     ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/pulsevs/assets)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/_install.py
     "# Written by cmake --install: where the installed assets are, from this folder.\n"
     "ASSETS = \"${PULSEVS_PYTHON_TO_ASSETS}\"\n")
install(TARGETS _pulsevs LIBRARY DESTINATION ${PULSEVS_INSTALL_PYTHON})
install(FILES ${PULSEVS_PYTHON_FILES} ${CMAKE_CURRENT_BINARY_DIR}/_install.py
        DESTINATION ${PULSEVS_INSTALL_PYTHON})
