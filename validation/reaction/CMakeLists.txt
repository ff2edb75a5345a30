# `rhomp validate reaction`: the wall-clock reaction latency of the receding horizon over random phases.
add_library(rhomp_validation_reaction reaction_latency.cpp validate_command.cpp)
target_include_directories(rhomp_validation_reaction PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(rhomp_validation_reaction
  PUBLIC rhomp_common
  PRIVATE rhomp_run rhomp_scenario nlohmann_json::nlohmann_json)
rhomp_set_warnings(rhomp_validation_reaction)

# The command lives in the rhomp executable (src/app/main.cpp calls app::runValidateReaction).
target_link_libraries(rhomp PRIVATE rhomp_validation_reaction)
