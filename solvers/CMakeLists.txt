# Solver layers, generic over any chain problem: ode (integrators), problem (the ChainProblem
# interface with its data object, and the thread pool its evaluations run on), eks, ipopt.
add_subdirectory(ode)

add_library(rhomp_problem problem/chain_problem.cpp problem/thread_pool.cpp)
target_include_directories(rhomp_problem PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> $<INSTALL_INTERFACE:include/rhomp>)
target_link_libraries(rhomp_problem PUBLIC Eigen3::Eigen Threads::Threads rhomp_abi)
rhomp_set_warnings(rhomp_problem)

add_library(rhomp_eks eks/extended_kalman_smoother.cpp)
target_link_libraries(rhomp_eks PUBLIC rhomp_problem PRIVATE rhomp_common)
rhomp_set_warnings(rhomp_eks)

# The Ipopt reference of a chain problem (soft and hard-constraint forms); Ipopt's headers
# stay in its .cpp, so users compile against Eigen only.
add_library(rhomp_ipopt ipopt/chain_evaluation.cpp ipopt/ipopt_solver.cpp)
target_link_libraries(rhomp_ipopt PUBLIC rhomp_problem PRIVATE rhomp_common PkgConfig::IPOPT)
rhomp_set_warnings(rhomp_ipopt)
