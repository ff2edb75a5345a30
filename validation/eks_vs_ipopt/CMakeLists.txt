# `rhomp validate eks-ipopt`: the EKS against Ipopt on sampled horizon problems of a scenario.
add_library(rhomp_validation_eks_ipopt eks_vs_ipopt.cpp)
target_include_directories(rhomp_validation_eks_ipopt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(rhomp_validation_eks_ipopt
  PUBLIC rhomp_common rhomp_ipopt rhomp_validation_distributed
  PRIVATE rhomp_scenario rhomp_optimize rhomp_eks rhomp_run nlohmann_json::nlohmann_json)
rhomp_set_warnings(rhomp_validation_eks_ipopt)

