# `rhomp validate stiffness`: the integrators of solvers/ode against the CTRNN and MP dynamics.
add_library(rhomp_validation_stiffness replay.cpp stiffness.cpp stiffness_sweeps.cpp stiffness_recommendation.cpp stiffness_report.cpp)
target_include_directories(rhomp_validation_stiffness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(rhomp_validation_stiffness
  PUBLIC rhomp_common rhomp_motion
  PRIVATE rhomp_validation_distributed
  PRIVATE rhomp_scenario rhomp_risk nlohmann_json::nlohmann_json Threads::Threads)
rhomp_set_warnings(rhomp_validation_stiffness)

