find_package(benchmark REQUIRED)

add_executable(bench_robot robot_benchmarks.cpp)
target_link_libraries(bench_robot PRIVATE rhomp_scenario rhomp_robot benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(bench_robot PRIVATE RHOMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rhomp_set_warnings(bench_robot)

add_executable(bench_motion motion_benchmarks.cpp)
target_link_libraries(bench_motion PRIVATE rhomp_scenario rhomp_run benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(bench_motion PRIVATE RHOMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rhomp_set_warnings(bench_motion)

add_executable(bench_optimizer optimizer_benchmarks.cpp)
target_link_libraries(bench_optimizer PRIVATE rhomp_scenario rhomp_horizon rhomp_ipopt benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(bench_optimizer PRIVATE RHOMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rhomp_set_warnings(bench_optimizer)

add_executable(bench_plant plant_benchmarks.cpp)
target_link_libraries(bench_plant PRIVATE rhomp_plant benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(bench_plant PRIVATE RHOMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rhomp_set_warnings(bench_plant)
