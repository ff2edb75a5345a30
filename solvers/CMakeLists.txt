# Solver layers: ode (integrators) now; problem, eks and ipopt follow.
add_subdirectory(ode)
