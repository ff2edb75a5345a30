# `cmake --install build --prefix P`: the rhomp command, the libraries with their public headers,
# rhomp's data folder (the replay page with three.js, the models and scenarios) and the CMake
# package, so that other projects use find_package(rhomp CONFIG REQUIRED) and link rhomp::rhomp
# (or a layer: rhomp::robot, rhomp::scenario, rhomp::eks, ...).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The layers, in the order of the folders; exported as rhomp::<name without the prefix>.
set(RHOMP_EXPORTED_LIBRARIES
  rhomp_abi rhomp_common rhomp_simbody rhomp_robot rhomp_plant rhomp_risk rhomp_motion rhomp_control rhomp_predict
  rhomp_optimize rhomp_scenario rhomp_horizon rhomp_view rhomp_run
  rhomp_ode rhomp_problem rhomp_eks rhomp_ipopt)
foreach(library IN LISTS RHOMP_EXPORTED_LIBRARIES)
  string(REGEX REPLACE "^rhomp_" "" name ${library})
  set_target_properties(${library} PROPERTIES EXPORT_NAME ${name})
endforeach()
# rhomp::rhomp: every layer.
add_library(rhomp_library INTERFACE)
target_link_libraries(rhomp_library INTERFACE rhomp_run rhomp_horizon rhomp_view rhomp_ipopt)
set_target_properties(rhomp_library PROPERTIES EXPORT_NAME rhomp)

install(TARGETS ${RHOMP_EXPORTED_LIBRARIES} rhomp_library EXPORT rhompTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rhomp)
# The command finds librhomp_ode.so beside it, wherever the prefix is moved.
set_target_properties(rhomp PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS rhomp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Headers keep their include paths ("robot/robot_model.hpp", "eks/extended_kalman_smoother.hpp").
install(DIRECTORY src/ solvers/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rhomp
        FILES_MATCHING PATTERN "*.hpp" PATTERN "app" EXCLUDE PATTERN "web" EXCLUDE PATTERN "scenario_builder.hpp" EXCLUDE)

# The data folder (common/data_directory.hpp): share/rhomp.
set(RHOMP_DATA_DESTINATION ${CMAKE_INSTALL_DATADIR}/rhomp)
install(FILES src/view/web/replay.html src/view/web/replay.css src/view/web/replay.js DESTINATION ${RHOMP_DATA_DESTINATION}/web)
install(FILES ${RHOMP_THREE_JS} DESTINATION ${RHOMP_DATA_DESTINATION} OPTIONAL)
install(DIRECTORY models/ DESTINATION ${RHOMP_DATA_DESTINATION}/models)

set(RHOMP_CMAKE_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rhomp)
install(EXPORT rhompTargets NAMESPACE rhomp:: DESTINATION ${RHOMP_CMAKE_DESTINATION})
configure_package_config_file(cmake/rhompConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/rhompConfig.cmake
                              INSTALL_DESTINATION ${RHOMP_CMAKE_DESTINATION} PATH_VARS RHOMP_DATA_DESTINATION)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rhompConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rhompConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/rhompConfigVersion.cmake
        DESTINATION ${RHOMP_CMAKE_DESTINATION})
