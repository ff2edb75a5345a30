# Every third-party package rhomp uses, found the way ../shared/notes/dependencies.md describes.
# All are Debian packages (scripts/install_dependencies.sh installs them).

find_package(Eigen3 3.3 REQUIRED NO_MODULE)              # Eigen3::Eigen
find_package(Simbody 3.7 REQUIRED)                       # SimTKsimbody SimTKmath SimTKcommon
find_package(SUNDIALS 6 REQUIRED)                        # SUNDIALS::cvode_static, ... (used by solvers/ode only)
find_package(fcl 0.7 REQUIRED)                           # fcl
find_package(urdfdom REQUIRED)                           # urdfdom::urdfdom_model (no version: its config says "unknown")
find_package(console_bridge REQUIRED)                    # urdfdom reports parse errors through it
find_package(tinyxml2 REQUIRED)                          # XML pre-pass of URDF files (line numbers, <capsule>)
find_package(assimp REQUIRED)                            # collision meshes (STL, OBJ, DAE, ...)
find_package(Qhull REQUIRED)                             # Qhull::qhull_r: convex hulls of collision meshes
find_package(yaml-cpp REQUIRED)                          # scene and scenario files
find_package(nlohmann_json 3 REQUIRED)                   # JSON outputs
find_package(CLI11 REQUIRED)                             # the rhomp command line
find_package(Threads REQUIRED)                           # Threads::Threads: the receding horizon's worker thread
find_package(MPI COMPONENTS CXX)                         # MPI::MPI_CXX (optional): studies over MPI ranks

find_package(PkgConfig REQUIRED)
# Ipopt 3.11 has no CMake config; its headers need HAVE_CSTDDEF (the .pc file sets it).
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)


# Debian builds Simbody 3.7 without NDEBUG, and SimTK::CacheEntryInfo has debug-only members: a
# translation unit that includes Simbody headers with NDEBUG defined disagrees with the library
# on class layouts, and libSimTKcommon then calls our inline copies and crashes. Every target
# that includes Simbody headers links rhomp_simbody, which compiles it without NDEBUG.
add_library(rhomp_simbody INTERFACE)
target_link_libraries(rhomp_simbody INTERFACE SimTKsimbody SimTKmath SimTKcommon)
target_compile_options(rhomp_simbody INTERFACE -UNDEBUG)
