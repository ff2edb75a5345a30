# The fuzz targets of the parsers: the URDF reader (to the collision model, as `rhomp inspect`),
# the scenario reader with its includes, the scene file and the command line. Each is one
# LLVMFuzzerTestOneInput.
#  - Normal builds: <target>_replay runs it over its corpus (corpus/<target>: the seeds, and as
#    regression-* every input that once crashed or hung), as a ctest.
#  - RHOMP_FUZZ=ON (clang): <target> is a libFuzzer binary (scripts/test.sh runs each for a minute);
#    the same ctest replays the corpus through it.
set(RHOMP_FUZZ_TARGETS urdf scenario scene cli)
set(fuzz_urdf_libraries rhomp_robot)
set(fuzz_scenario_libraries rhomp_scenario)
set(fuzz_scene_libraries rhomp_scenario)
set(fuzz_cli_libraries rhomp_command_line)

if(RHOMP_FUZZ)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libclang_rt.fuzzer-${CMAKE_SYSTEM_PROCESSOR}.a
                  OUTPUT_VARIABLE RHOMP_LIBFUZZER OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
foreach(target IN LISTS RHOMP_FUZZ_TARGETS)
  if(RHOMP_FUZZ)
    set(executable fuzz_${target})
    add_executable(${executable} fuzz_${target}.cpp)
    target_compile_options(${executable} PRIVATE -fsanitize=fuzzer)
    # libFuzzer's archive as a library of its own: -fsanitize=fuzzer would put libstdc++ before the
    # shared AddressSanitizer runtime that the sanitized build links (CMakeLists.txt).
    target_link_libraries(${executable} PRIVATE ${RHOMP_LIBFUZZER})
    set(replay ${executable} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})  # each input once
  else()
    set(executable fuzz_${target}_replay)
    add_executable(${executable} fuzz_${target}.cpp replay_main.cpp)
    set(replay ${executable} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
  endif()
  if(BUILD_TESTING)
    add_test(NAME fuzz_${target}_corpus COMMAND ${replay})
    set_tests_properties(fuzz_${target}_corpus PROPERTIES TIMEOUT 600)
  endif()
  target_link_libraries(${executable} PRIVATE ${fuzz_${target}_libraries})
  target_compile_definitions(${executable} PRIVATE RHOMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  rhomp_set_warnings(${executable})
endforeach()
