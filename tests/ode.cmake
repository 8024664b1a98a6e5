# Bubble laws and per-particle ODE solvers (issue 3): closed forms and independent integrators.
bubbly_add_test(test_bubble_laws SOURCES test_bubble_laws.cpp LIBS bubbly_solvers)
bubbly_add_test(test_bubble_rayleigh SOURCES test_bubble_rayleigh.cpp LIBS bubbly_solvers)
bubbly_add_test(test_bubble_oscillation SOURCES test_bubble_oscillation.cpp LIBS bubbly_solvers)
bubbly_add_test(test_bubble_ikw SOURCES test_bubble_ikw.cpp LIBS bubbly_solvers)
bubbly_add_test(test_ode_order SOURCES test_ode_order.cpp LIBS bubbly_solvers)
bubbly_add_test(test_ode_stiff SOURCES test_ode_stiff.cpp LIBS bubbly_solvers)
bubbly_add_test(test_ode_batch SOURCES test_ode_batch.cpp LIBS bubbly_solvers)
bubbly_add_test(test_dopri5_forms SOURCES test_dopri5_forms.cpp LIBS bubbly_solvers)
