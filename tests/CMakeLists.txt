find_package(GTest REQUIRED)
include(GoogleTest)

# A sanitizer build: Python (not instrumented) loads the instrumented module only with the
# sanitizer runtimes preloaded; CPython's own allocations at exit are not leaks of ours. GCC's
# runtimes are libasan, libubsan, libtsan; clang's libclang_rt.asan (with UBSan's handlers inside)
# and libclang_rt.tsan.
set(RHOMP_PYTHON_PRELOAD "")
if(RHOMP_SANITIZE)
  set(runtimes "")
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    if(RHOMP_SANITIZE MATCHES "address")
      list(APPEND runtimes libclang_rt.asan-${CMAKE_SYSTEM_PROCESSOR}.so)
    elseif(RHOMP_SANITIZE MATCHES "undefined")
      list(APPEND runtimes libclang_rt.ubsan_standalone-${CMAKE_SYSTEM_PROCESSOR}.so)
    endif()
    if(RHOMP_SANITIZE MATCHES "thread")
      list(APPEND runtimes libclang_rt.tsan-${CMAKE_SYSTEM_PROCESSOR}.so)
    endif()
  else()
    set(sanitizers address undefined thread)
    set(gcc_runtimes libasan.so libubsan.so libtsan.so)
    foreach(sanitizer runtime IN ZIP_LISTS sanitizers gcc_runtimes)
      if(RHOMP_SANITIZE MATCHES "${sanitizer}")
        list(APPEND runtimes ${runtime})
      endif()
    endforeach()
  endif()
  foreach(runtime IN LISTS runtimes)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${runtime} OUTPUT_VARIABLE library OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND RHOMP_PYTHON_PRELOAD ${library})
  endforeach()
  string(REPLACE ";" ":" RHOMP_PYTHON_PRELOAD "${RHOMP_PYTHON_PRELOAD}")
endif()

# rhomp_add_test(NAME SOURCES... [LIBS ...] [COST SECONDS]): one GoogleTest binary, its cases
# registered with ctest. COST (about its slowest case's seconds in the sanitized build) makes
# `ctest -j` start the long cases first on a fresh build, which has no timings of its own yet.
function(rhomp_add_test name)
  cmake_parse_arguments(ARG "" "COST" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE RHOMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  rhomp_set_warnings(${name})
  if(NOT ARG_COST)
    set(ARG_COST 0)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES COST ${ARG_COST})
endfunction()

rhomp_add_test(test_urdf_reader SOURCES robot/test_urdf_reader.cpp LIBS rhomp_robot)
rhomp_add_test(test_robot_model SOURCES robot/test_robot_model.cpp LIBS rhomp_robot rhomp_simbody)
rhomp_add_test(test_collision_model SOURCES robot/test_collision_model.cpp LIBS rhomp_scenario rhomp_robot fcl)
rhomp_add_test(test_joint_limit_cost SOURCES robot/test_joint_limit_cost.cpp LIBS rhomp_robot)
rhomp_add_test(test_no_allocation SOURCES robot/test_no_allocation.cpp LIBS rhomp_scenario)
rhomp_add_test(test_scene_file SOURCES scenario/test_scene_file.cpp LIBS rhomp_scenario)
rhomp_add_test(test_cli SOURCES app/test_cli.cpp LIBS rhomp_common)
target_compile_definitions(test_cli PRIVATE RHOMP_EXECUTABLE="$<TARGET_FILE:rhomp>" RHOMP_VERSION="${PROJECT_VERSION}")
add_dependencies(test_cli rhomp)
rhomp_add_test(test_third_party_urdfs SOURCES robot/test_third_party_urdfs.cpp LIBS rhomp_robot)
rhomp_add_test(test_integrators SOURCES solvers/test_integrators.cpp LIBS rhomp_ode)
rhomp_add_test(test_cvode_with_simbody SOURCES solvers/test_cvode_with_simbody.cpp LIBS rhomp_ode rhomp_simbody)
rhomp_add_test(test_plant SOURCES plant/test_plant.cpp LIBS rhomp_plant rhomp_simbody)
rhomp_add_test(test_risk SOURCES risk/test_risk.cpp LIBS rhomp_risk)
rhomp_add_test(test_task_map SOURCES motion/test_task_map.cpp LIBS rhomp_motion)
rhomp_add_test(test_hierarchy SOURCES motion/test_hierarchy.cpp LIBS rhomp_scenario)
rhomp_add_test(test_neuron_stability SOURCES motion/test_neuron_stability.cpp LIBS rhomp_scenario)
rhomp_add_test(test_rmrc SOURCES control/test_rmrc.cpp LIBS rhomp_scenario)
rhomp_add_test(test_scenario_file SOURCES scenario/test_scenario_file.cpp LIBS rhomp_scenario)
rhomp_add_test(test_closed_loop_run SOURCES run/test_closed_loop_run.cpp LIBS rhomp_run COST 80)
rhomp_add_test(test_controller SOURCES run/test_controller.cpp LIBS rhomp_run rhomp_horizon)
rhomp_add_test(test_faults SOURCES run/test_faults.cpp LIBS rhomp_run rhomp_horizon nlohmann_json::nlohmann_json)
target_compile_definitions(test_faults PRIVATE RHOMP_EXECUTABLE="$<TARGET_FILE:rhomp>")
add_dependencies(test_faults rhomp)
rhomp_add_test(test_receding_horizon SOURCES horizon/test_receding_horizon.cpp LIBS rhomp_horizon rhomp_scenario)
rhomp_add_test(test_eks SOURCES solvers/test_eks.cpp LIBS rhomp_eks)
rhomp_add_test(test_thread_pool SOURCES solvers/test_thread_pool.cpp LIBS rhomp_problem)
rhomp_add_test(test_transition SOURCES optimize/test_transition.cpp LIBS rhomp_scenario)
rhomp_add_test(test_horizon_problem SOURCES optimize/test_horizon_problem.cpp LIBS rhomp_optimize rhomp_eks rhomp_scenario)
rhomp_add_test(test_ipopt SOURCES solvers/test_ipopt.cpp LIBS rhomp_ipopt rhomp_eks rhomp_optimize rhomp_scenario)
rhomp_add_test(test_eks_vs_ipopt SOURCES validation/test_eks_vs_ipopt.cpp LIBS rhomp_validation_eks_ipopt rhomp_eks nlohmann_json::nlohmann_json COST 300)
target_compile_definitions(test_eks_vs_ipopt PRIVATE RHOMP_EXECUTABLE="$<TARGET_FILE:rhomp>")
rhomp_add_test(test_work_units SOURCES validation/test_work_units.cpp LIBS rhomp_validation_distributed)
add_dependencies(test_eks_vs_ipopt rhomp)
rhomp_add_test(test_reaction_validation SOURCES validation/test_reaction.cpp LIBS rhomp_validation_reaction nlohmann_json::nlohmann_json)
target_compile_definitions(test_reaction_validation PRIVATE RHOMP_EXECUTABLE="$<TARGET_FILE:rhomp>")
add_dependencies(test_reaction_validation rhomp)
rhomp_add_test(test_claims_validation SOURCES validation/test_claims.cpp LIBS rhomp_validation_claims nlohmann_json::nlohmann_json)
target_compile_definitions(test_claims_validation PRIVATE RHOMP_EXECUTABLE="$<TARGET_FILE:rhomp>")
add_dependencies(test_claims_validation rhomp)
rhomp_add_test(test_soak_validation SOURCES validation/test_soak.cpp LIBS rhomp_validation_soak nlohmann_json::nlohmann_json COST 220)
rhomp_add_test(test_stiffness_validation SOURCES validation/test_stiffness.cpp LIBS rhomp_validation_stiffness rhomp_run rhomp_scenario nlohmann_json::nlohmann_json)
target_compile_definitions(test_stiffness_validation PRIVATE RHOMP_EXECUTABLE="$<TARGET_FILE:rhomp>")
add_dependencies(test_stiffness_validation rhomp)

# The replay page DIR/view.html: its content, and in headless Chromium (skipped without it).
rhomp_add_test(test_replay_page SOURCES view/test_replay_page.cpp LIBS rhomp_view rhomp_run rhomp_scenario nlohmann_json::nlohmann_json)
target_compile_definitions(test_replay_page PRIVATE RHOMP_EXECUTABLE="$<TARGET_FILE:rhomp>")
add_dependencies(test_replay_page rhomp)
add_test(NAME test_replay_page_browser
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/view/test_replay_page.py --rhomp $<TARGET_FILE:rhomp>
                 --out ${CMAKE_CURRENT_BINARY_DIR}/view/replay_page_browser)
set_tests_properties(test_replay_page_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
# A third-party robot drawn from its meshes (the UR10's convex hulls).
add_test(NAME test_replay_page_browser_meshes
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/view/test_replay_page.py --rhomp $<TARGET_FILE:rhomp>
                 --scenario ${PROJECT_SOURCE_DIR}/models/scenarios/reach-avoid-ur10.yaml --duration 2
                 --out ${CMAKE_CURRENT_BINARY_DIR}/view/replay_page_browser_meshes)
set_tests_properties(test_replay_page_browser_meshes PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# The notebooks of notebooks_export/: committed without outputs, and every one executed by
# scripts/export_notebooks.sh on small outputs the test produces (a 3 s candy run, eks-ipopt, stiffness).
add_test(NAME test_notebooks
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/notebooks/test_notebooks.py $<TARGET_FILE:rhomp> ${PROJECT_SOURCE_DIR})
set_tests_properties(test_notebooks PROPERTIES TIMEOUT 300 COST 70 ENVIRONMENT "RHOMP_PYTHON_PRELOAD=${RHOMP_PYTHON_PRELOAD}")

# The installed package (cmake --install): an outside project builds against it, and the
# installed command runs from another folder.
add_test(NAME test_install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(test_install PROPERTIES ENVIRONMENT "RHOMP_PYTHON_PRELOAD=${RHOMP_PYTHON_PRELOAD};RHOMP_SANITIZED=${RHOMP_SANITIZE}")

# The Python module (src/python) against the C++ it wraps, in Debian's python3 with pytest.
if(TARGET rhomp_python)
  add_executable(eks_reference python/eks_reference.cpp)
  target_link_libraries(eks_reference PRIVATE rhomp_scenario rhomp_eks nlohmann_json::nlohmann_json)
  add_test(NAME test_python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(test_python PROPERTIES COST 240 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;RHOMP_EXECUTABLE=$<TARGET_FILE:rhomp>;RHOMP_EKS_REFERENCE=$<TARGET_FILE:eks_reference>;RHOMP_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(RHOMP_PYTHON_PRELOAD)
    set_property(TEST test_python APPEND PROPERTY ENVIRONMENT "LD_PRELOAD=${RHOMP_PYTHON_PRELOAD}" "ASAN_OPTIONS=detect_leaks=0")
  endif()
endif()

# The layers of README.md's Layers table against every #include of src/, solvers/, validation/
# (and the check itself on a made-up tree with arrows up and within a layer).
add_test(NAME Layers.IncludesPointDown COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME Layers.TheCheckFindsWrongArrows COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.py --self-test)
# The scenario format's key reference against the reader's tables (`rhomp keys`), and the
# examples' keys against them
add_test(NAME ScenarioReference.NamesEveryKeyTheReaderAccepts
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scenario/check_key_reference.py ${PROJECT_SOURCE_DIR} $<TARGET_FILE:rhomp>)
add_test(NAME ScenarioReference.TheCheckFindsAStaleReferenceAndUnknownKeys
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scenario/check_key_reference.py --self-test)

# Studies on a cluster (README "Running studies on a cluster"): the job-array script's shards merged,
# a killed shard resumed, and mpirun -np 2 where MPI is built, against one process. Not in the
# sanitized builds: their shard, merge and resume tests are test_eks_vs_ipopt's.
if(NOT RHOMP_SANITIZE)
  add_test(NAME test_cluster_study COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/validation/test_cluster_study.sh $<TARGET_FILE:rhomp>
                                           ${PROJECT_SOURCE_DIR} "$<$<TARGET_EXISTS:MPI::MPI_CXX>:${MPIEXEC_EXECUTABLE}>")
  set_tests_properties(test_cluster_study PROPERTIES COST 60 LABELS cluster)
endif()
