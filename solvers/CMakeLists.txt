# Integrators generic over any right-hand side; header-only but for the CVODE adapter.
add_library(bubbly_solvers INTERFACE)
target_link_libraries(bubbly_solvers INTERFACE bubbly_physics Eigen3::Eigen SUNDIALS::cvode_shared)
