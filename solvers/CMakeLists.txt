# Integrators generic over any right-hand side (solvers/README.md). Header-only but for the
# CVODE adapter and the statistics printer.
add_library(bubbly_solvers STATIC cvode.cpp batch.cpp)
target_link_libraries(bubbly_solvers
  PUBLIC bubbly_physics Eigen3::Eigen OpenMP::OpenMP_CXX SUNDIALS::cvode_shared
         SUNDIALS::nvecserial_shared SUNDIALS::sunlinsoldense_shared
         SUNDIALS::sunmatrixdense_shared
  PRIVATE bubbly_warnings)
