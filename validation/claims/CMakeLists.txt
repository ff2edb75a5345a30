# `rhomp validate claims`: the MP layer alone against the receding horizon, row by row of the paper's claims.
add_library(rhomp_validation_claims claims.cpp)
target_include_directories(rhomp_validation_claims PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(rhomp_validation_claims
  PUBLIC rhomp_common rhomp_run
  PRIVATE rhomp_scenario rhomp_view rhomp_validation_distributed nlohmann_json::nlohmann_json)
rhomp_set_warnings(rhomp_validation_claims)

