# One library per layer; arrows point down (see ../shared/DESIGN.md).

add_library(rhomp_common INTERFACE)
target_include_directories(rhomp_common INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/rhomp>)
target_link_libraries(rhomp_common INTERFACE Eigen3::Eigen rhomp_abi)

# Lets tests forbid Eigen heap allocation in per-step code (Eigen::internal::set_is_malloc_allowed).
# EIGEN_DONT_PARALLELIZE: Eigen stays single-threaded where OpenMP is on (rhomp parallelizes itself).
target_compile_definitions(rhomp_common INTERFACE EIGEN_RUNTIME_NO_MALLOC EIGEN_DONT_PARALLELIZE)

add_library(rhomp_robot
  robot/urdf_reader.cpp
  robot/robot_model.cpp
  robot/simbody_system.cpp
  robot/mesh_loader.cpp
  robot/convex_hull.cpp
  robot/collision_model.cpp
  robot/smooth_convex.cpp
  robot/pair_pruning.cpp
  robot/joint_limit_cost.cpp)
target_link_libraries(rhomp_robot
  PUBLIC rhomp_common Eigen3::Eigen
  PRIVATE SimTKsimbody SimTKmath SimTKcommon fcl urdfdom::urdfdom_model console_bridge::console_bridge tinyxml2::tinyxml2 assimp::assimp Qhull::qhull_r)
rhomp_set_warnings(rhomp_robot)
# The one file that includes Simbody headers is compiled as Debian compiled Simbody (no NDEBUG).
set_source_files_properties(robot/simbody_system.cpp PROPERTIES COMPILE_OPTIONS -UNDEBUG)

# The robot that executes: kinematic or Simbody forward dynamics under computed torque. Its
# sources are compiled without NDEBUG (rhomp_simbody, for dynamic_plant.cpp); plant.hpp includes no Simbody.
add_library(rhomp_plant plant/plant.cpp plant/kinematic_plant.cpp plant/dynamic_plant.cpp plant/divergence.cpp)
target_link_libraries(rhomp_plant PUBLIC rhomp_robot PRIVATE rhomp_simbody)
rhomp_set_warnings(rhomp_plant)

add_library(rhomp_risk risk/hand_tracker.cpp risk/hand_risk.cpp risk/risk.cpp)
target_link_libraries(rhomp_risk PUBLIC rhomp_common)
rhomp_set_warnings(rhomp_risk)

add_library(rhomp_motion motion/task_map.cpp motion/world_state.cpp motion/hierarchy.cpp motion/neuron_stability.cpp)
target_link_libraries(rhomp_motion PUBLIC rhomp_robot rhomp_ode)
rhomp_set_warnings(rhomp_motion)

add_library(rhomp_control control/rmrc.cpp)
target_link_libraries(rhomp_control PUBLIC rhomp_motion rhomp_robot)
rhomp_set_warnings(rhomp_control)

add_library(rhomp_predict predict/kinematic_simulator.cpp)
target_link_libraries(rhomp_predict PUBLIC rhomp_control rhomp_motion)
rhomp_set_warnings(rhomp_predict)

# The paper's horizon problem (eq. 11): the transition with its exact derivatives and the named
# cost terms, as a solvers/problem ChainProblem.
add_library(rhomp_optimize optimize/transition.cpp optimize/horizon_problem.cpp)
target_link_libraries(rhomp_optimize PUBLIC rhomp_predict rhomp_problem)
rhomp_set_warnings(rhomp_optimize)

# The receding horizon: a block's prediction and optimization, and the interruptible scheduler,
# configured by a HorizonConfig (the scenario builds it).
add_library(rhomp_horizon horizon/horizon_config.cpp horizon/block_planner.cpp horizon/receding_horizon.cpp)
target_link_libraries(rhomp_horizon PUBLIC rhomp_optimize rhomp_predict rhomp_eks Threads::Threads)
rhomp_set_warnings(rhomp_horizon)

add_library(rhomp_scenario scenario/yaml_reader.cpp scenario/scene_file.cpp scenario/scenario.cpp scenario/scenario_robot.cpp
            scenario/scenario_human.cpp scenario/scenario_parameters.cpp scenario/scenario_optimizer.cpp scenario/scenario_motion.cpp
            scenario/hand_sensor.cpp scenario/scenario_keys.cpp)
target_link_libraries(rhomp_scenario PUBLIC rhomp_predict rhomp_risk rhomp_robot rhomp_plant rhomp_eks rhomp_optimize rhomp_horizon yaml-cpp)
rhomp_set_warnings(rhomp_scenario)

# The replay page DIR/view.html (view/replay_page.hpp): its code is read from view/web, three.js
# from the npm package pinned in view/web/package-lock.json, installed into the build tree by npm ci.
set(RHOMP_VIEW_WEB_BUILD ${CMAKE_BINARY_DIR}/view-web)
set(RHOMP_THREE_JS ${RHOMP_VIEW_WEB_BUILD}/node_modules/three/build/three.min.js CACHE INTERNAL "three.js of the replay page")
file(MAKE_DIRECTORY ${RHOMP_VIEW_WEB_BUILD})
find_program(RHOMP_NPM npm)
if(RHOMP_NPM)
  add_custom_command(OUTPUT ${RHOMP_THREE_JS}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/view/web/package.json
            ${CMAKE_CURRENT_SOURCE_DIR}/view/web/package-lock.json ${RHOMP_VIEW_WEB_BUILD}
    # Offline, the build goes on without it (rhomp then warns that it wrote no view.html).
    COMMAND sh -c "'${RHOMP_NPM}' ci --no-audit --no-fund --loglevel=error && touch '${RHOMP_THREE_JS}' || echo 'warning: npm ci failed: no three.js for view.html'"
    WORKING_DIRECTORY ${RHOMP_VIEW_WEB_BUILD}
    DEPENDS view/web/package.json view/web/package-lock.json
    COMMENT "npm ci: three.js for the replay page" VERBATIM)
else()
  message(WARNING "npm not found: rhomp writes no view.html until three.js is at ${RHOMP_THREE_JS}")
  add_custom_command(OUTPUT ${RHOMP_THREE_JS} COMMAND ${CMAKE_COMMAND} -E echo "npm not found: no three.js")
endif()
add_custom_target(rhomp_view_web ALL DEPENDS ${RHOMP_THREE_JS})
add_library(rhomp_view view/replay_page.cpp)
target_link_libraries(rhomp_view PUBLIC rhomp_scenario PRIVATE nlohmann_json::nlohmann_json)
# rhomp's data folder in the build tree, laid out as the installed share/rhomp
# (common/data_directory.hpp): links to the page's sources, three.js and the models.
set(RHOMP_STAGED_DATA ${CMAKE_BINARY_DIR}/share/rhomp)
file(MAKE_DIRECTORY ${RHOMP_STAGED_DATA})
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/view/web ${RHOMP_STAGED_DATA}/web SYMBOLIC)
file(CREATE_LINK ${RHOMP_THREE_JS} ${RHOMP_STAGED_DATA}/three.min.js SYMBOLIC)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/models ${RHOMP_STAGED_DATA}/models SYMBOLIC)
add_dependencies(rhomp_view rhomp_view_web)
rhomp_set_warnings(rhomp_view)

add_library(rhomp_run run/command_source.cpp run/controller.cpp run/run_recorder.cpp run/closed_loop_run.cpp run/summary_text.cpp)
target_link_libraries(rhomp_run PUBLIC rhomp_scenario PRIVATE rhomp_horizon rhomp_plant nlohmann_json::nlohmann_json)
rhomp_set_warnings(rhomp_run)

# The command line alone (CLI11), for the executable and the command-line fuzz target.
# The studies' option structs are the validation libraries' own (validation/*/).
set(RHOMP_STUDIES rhomp_validation_eks_ipopt rhomp_validation_reaction rhomp_validation_claims rhomp_validation_stiffness
                  rhomp_validation_soak)
add_library(rhomp_command_line app/command_line.cpp)
target_link_libraries(rhomp_command_line PUBLIC rhomp_common ${RHOMP_STUDIES} PRIVATE CLI11::CLI11)
target_compile_definitions(rhomp_command_line PRIVATE RHOMP_VERSION="${PROJECT_VERSION}")
rhomp_set_warnings(rhomp_command_line)

add_executable(rhomp app/main.cpp app/robot_commands.cpp app/run_command.cpp app/view_command.cpp app/keys_command.cpp app/validate_commands.cpp)
# Open MPI the first library the executable needs: Ipopt's sequential MUMPS (libdmumps_seq,
# libmumps_common_seq) exports stub MPI functions (MPI_Comm_rank always 0, ...), and the first
# library of the lookup order provides MPI_* (validation/distributed checks it at MPI_Init).
if(TARGET MPI::MPI_CXX)
  target_link_options(rhomp BEFORE PRIVATE "LINKER:--push-state,--no-as-needed" ${MPI_CXX_LIBRARIES} "LINKER:--pop-state")
endif()
target_link_libraries(rhomp PRIVATE rhomp_command_line ${RHOMP_STUDIES} rhomp_run rhomp_view rhomp_scenario rhomp_robot
                                    nlohmann_json::nlohmann_json)
rhomp_set_warnings(rhomp)

# The Python module `rhomp` (pybind11) for Debian's /usr/bin/python3: build/python/rhomp*.so,
# installed into lib/python3/dist-packages. Built when pybind11-dev is installed.
if(EXISTS /usr/bin/python3 AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python of rhomp's module")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG)
if(Python3_FOUND AND pybind11_FOUND)
  pybind11_add_module(rhomp_python NO_EXTRAS python/rhomp_module.cpp)
  set_target_properties(rhomp_python PROPERTIES OUTPUT_NAME rhomp LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python
                                                INSTALL_RPATH "$ORIGIN/../..")
  target_link_libraries(rhomp_python PRIVATE rhomp_run rhomp_view rhomp_horizon rhomp_ipopt rhomp_eks rhomp_scenario rhomp_ode)
  target_compile_definitions(rhomp_python PRIVATE RHOMP_VERSION="${PROJECT_VERSION}")
  install(TARGETS rhomp_python LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages)
else()
  message(STATUS "pybind11 or Python 3 not found: no Python module (scripts/install_dependencies.sh installs them)")
endif()
