# Solver layers (ode, problem, eks, ipopt) are added here as they are built.
