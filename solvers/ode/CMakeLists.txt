# librhomp_ode: CVODE and ARKODE (static, PRIVATE, symbols hidden) behind a SUNDIALS-free header, so that it
# coexists with Simbody's own copy of old SUNDIALS N_Vector functions (notes/dependencies.md).
add_library(rhomp_ode SHARED integrator.cpp cvode_integrator.cpp arkode_integrator.cpp explicit_integrators.cpp)
target_include_directories(rhomp_ode PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/..> $<INSTALL_INTERFACE:include/rhomp>)
target_link_libraries(rhomp_ode
  PUBLIC Eigen3::Eigen rhomp_abi
  PRIVATE SUNDIALS::cvode_static SUNDIALS::arkode_static SUNDIALS::nvecserial_static SUNDIALS::sunmatrixdense_static
          SUNDIALS::sunlinsoldense_static SUNDIALS::sunnonlinsolfixedpoint_static)
set_target_properties(rhomp_ode PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_options(rhomp_ode PRIVATE "LINKER:--exclude-libs,ALL")
rhomp_set_warnings(rhomp_ode)
