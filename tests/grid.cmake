# The independent 1D Lagrangian grid solver (kind = "grid", issue 6): the exact release, the
# wall's impulse, energy, time order, and its agreement with the SPH solver.
bubbly_add_test(test_grid SOURCES test_grid.cpp LIBS bubbly_framework HDF5::HDF5
                nlohmann_json::nlohmann_json)
# Linear waves (verification.md): the Wood speed, on the grid.
bubbly_add_test(test_linear_waves SOURCES test_linear_waves.cpp LIBS bubbly_framework)
