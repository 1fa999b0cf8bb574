# `cmake --install build --prefix P`: the libraries (static), their public headers under
# P/include/pulsevs, the assets under P/share/pulsevs/assets, and pulsevsConfig.cmake with the
# namespaced targets pulsevs::core, ::control, ::vision, ::renderer, ::robot, ::io, ::sim,
# ::studies (examples/cpp is a consumer; tests/package_test.sh builds and runs it).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(PULSEVS_INSTALL_INCLUDE ${CMAKE_INSTALL_INCLUDEDIR}/pulsevs)
set(PULSEVS_INSTALL_ASSETS ${CMAKE_INSTALL_DATADIR}/pulsevs/assets)
set(PULSEVS_INSTALL_CMAKE ${CMAKE_INSTALL_LIBDIR}/cmake/pulsevs)
set(PULSEVS_LIBRARIES core control vision renderer robot io sim studies)

foreach(lib IN LISTS PULSEVS_LIBRARIES)
  set_target_properties(pulsevs_${lib} PROPERTIES EXPORT_NAME ${lib})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${lib}/ DESTINATION ${PULSEVS_INSTALL_INCLUDE}/${lib}
          FILES_MATCHING PATTERN "*.h" PATTERN "*_internal.h" EXCLUDE)
endforeach()
target_include_directories(pulsevs_core PUBLIC $<INSTALL_INTERFACE:${PULSEVS_INSTALL_INCLUDE}>)
# An installed program's io::AssetsRoot: the install's assets, from the prefix it was found at.
target_sources(pulsevs_io INTERFACE
               $<INSTALL_INTERFACE:$<INSTALL_PREFIX>/${CMAKE_INSTALL_DATADIR}/pulsevs/assets_dir.cc>)
target_compile_definitions(
  pulsevs_io INTERFACE
  $<INSTALL_INTERFACE:PULSEVS_INSTALLED_ASSETS_DIR="$<INSTALL_PREFIX>/${PULSEVS_INSTALL_ASSETS}">)
set_target_properties(pulsevs_warnings PROPERTIES EXPORT_NAME warnings)

list(TRANSFORM PULSEVS_LIBRARIES PREPEND pulsevs_ OUTPUT_VARIABLE _pulsevs_targets)
install(TARGETS ${_pulsevs_targets} pulsevs_warnings EXPORT pulsevsTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT pulsevsTargets NAMESPACE pulsevs:: DESTINATION ${PULSEVS_INSTALL_CMAKE})
install(FILES ${PROJECT_SOURCE_DIR}/io/assets_dir.cc
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pulsevs)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/assets/ DESTINATION ${PULSEVS_INSTALL_ASSETS})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/pulsevsConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/pulsevsConfig.cmake
                              INSTALL_DESTINATION ${PULSEVS_INSTALL_CMAKE})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pulsevsConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/pulsevsConfig.cmake
              ${PROJECT_BINARY_DIR}/pulsevsConfigVersion.cmake
        DESTINATION ${PULSEVS_INSTALL_CMAKE})
