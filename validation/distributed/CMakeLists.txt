# The processes of a study: one, a shard of a job array, or the ranks of an MPI world
# (Open MPI from Debian's libopenmpi-dev, found by CMake's FindMPI; optional).
add_library(rhomp_validation_distributed work_units.cpp folder_units.cpp study_folder.cpp)
target_include_directories(rhomp_validation_distributed PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(rhomp_validation_distributed PUBLIC rhomp_common PRIVATE Threads::Threads nlohmann_json::nlohmann_json)
if(TARGET MPI::MPI_CXX)
  target_link_libraries(rhomp_validation_distributed PRIVATE MPI::MPI_CXX)
  target_compile_definitions(rhomp_validation_distributed PRIVATE RHOMP_WITH_MPI)
  message(STATUS "MPI ${MPI_CXX_VERSION}: mpirun -np N rhomp validate eks-ipopt ... distributes the cases")
else()
  message(STATUS "MPI not found: studies run on one process or as --shard K/N job arrays "
                 "(install libopenmpi-dev openmpi-bin, or run scripts/install_dependencies.sh, for mpirun)")
endif()
rhomp_set_warnings(rhomp_validation_distributed)
