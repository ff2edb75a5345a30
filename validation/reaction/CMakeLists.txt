# `rhomp validate reaction`: the wall-clock reaction latency of the receding horizon over random phases.
add_library(rhomp_validation_reaction reaction_latency.cpp)
target_include_directories(rhomp_validation_reaction PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(rhomp_validation_reaction
  PUBLIC rhomp_common
  PRIVATE rhomp_run rhomp_scenario rhomp_view nlohmann_json::nlohmann_json)
rhomp_set_warnings(rhomp_validation_reaction)

