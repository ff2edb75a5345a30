# Solver layers: ode (integrators), problem (the chain structure of horizon problems), eks, ipopt.
add_subdirectory(ode)

# The horizon problem's structure and the EKS that solves it.
add_library(rhomp_problem problem/chain_problem.cpp)
target_include_directories(rhomp_problem PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rhomp_problem PUBLIC Eigen3::Eigen)
rhomp_set_warnings(rhomp_problem)

# The horizon problem of eq. 11 over the MP layer (uses src/predict, built after solvers/).
add_library(rhomp_horizon_problem problem/horizon_problem.cpp)
rhomp_set_warnings(rhomp_horizon_problem)

add_library(rhomp_eks eks/extended_kalman_smoother.cpp)
target_link_libraries(rhomp_eks PUBLIC rhomp_problem)
rhomp_set_warnings(rhomp_eks)

# The Ipopt reference of the horizon problem (soft and hard-constraint forms); Ipopt's headers
# stay in its .cpp, so users compile against Eigen only.
add_library(rhomp_ipopt ipopt/chain_evaluation.cpp ipopt/ipopt_solver.cpp)
target_link_libraries(rhomp_ipopt PUBLIC rhomp_problem PRIVATE rhomp_common PkgConfig::IPOPT)
rhomp_set_warnings(rhomp_ipopt)
