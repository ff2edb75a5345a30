# The fuzz targets of the parsers: the URDF reader (to the collision model, as `rhomp inspect`),
# the scenario reader with its includes, the scene file and the command line. Each is one
# LLVMFuzzerTestOneInput.
#  - Normal builds: <target>_replay runs it over its corpus (corpus/<target>: the seeds, and as
#    regression-* every input that once crashed or hung), as a ctest.
#  - RHOMP_FUZZ=ON (clang): <target> is a libFuzzer binary (scripts/test.sh --fuzz runs them).
set(RHOMP_FUZZ_TARGETS urdf scenario scene cli)
set(fuzz_urdf_libraries rhomp_robot)
set(fuzz_scenario_libraries rhomp_scenario)
set(fuzz_scene_libraries rhomp_scenario)
set(fuzz_cli_libraries rhomp_command_line)

foreach(target IN LISTS RHOMP_FUZZ_TARGETS)
  if(RHOMP_FUZZ)
    set(executable fuzz_${target})
    add_executable(${executable} fuzz_${target}.cpp)
    target_link_options(${executable} PRIVATE -fsanitize=fuzzer)
  else()
    set(executable fuzz_${target}_replay)
    add_executable(${executable} fuzz_${target}.cpp replay_main.cpp)
    add_test(NAME fuzz_${target}_corpus COMMAND ${executable} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    set_tests_properties(fuzz_${target}_corpus PROPERTIES TIMEOUT 600)
  endif()
  target_link_libraries(${executable} PRIVATE ${fuzz_${target}_libraries})
  target_compile_definitions(${executable} PRIVATE RHOMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  rhomp_set_warnings(${executable})
endforeach()
