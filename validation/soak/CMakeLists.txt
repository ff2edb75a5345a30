# `rhomp validate soak`: the full system for an hour of the task repeated, with a randomized human.
add_library(rhomp_validation_soak soak.cpp)
target_include_directories(rhomp_validation_soak PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(rhomp_validation_soak
  PUBLIC rhomp_common rhomp_run
  PRIVATE rhomp_scenario rhomp_horizon rhomp_plant rhomp_validation_distributed nlohmann_json::nlohmann_json)
rhomp_set_warnings(rhomp_validation_soak)

