# The validation studies built into the rhomp executable (`rhomp validate ...`), one library each.
# (validation/benchmarks is added by the top-level CMakeLists.txt under BUILD_BENCHMARKS.)
add_subdirectory(distributed)
add_subdirectory(eks_vs_ipopt)
add_subdirectory(reaction)
add_subdirectory(claims)
add_subdirectory(stiffness)
add_subdirectory(soak)
