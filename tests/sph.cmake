# Tests of the framework core and the liquid SPH (issue: framework core and 1D SPH liquid).
bubbly_add_test(test_kernels SOURCES test_kernels.cpp LIBS bubbly_framework)
bubbly_add_test(test_tait SOURCES test_tait.cpp LIBS bubbly_framework)
bubbly_add_test(test_release SOURCES test_release.cpp LIBS bubbly_framework)
bubbly_add_test(test_conservation SOURCES test_conservation.cpp LIBS bubbly_framework)
bubbly_add_test(test_time_order SOURCES test_time_order.cpp LIBS bubbly_framework)
bubbly_add_test(test_scene SOURCES test_scene.cpp LIBS bubbly_framework)
add_dependencies(test_scene bubbly)
bubbly_add_test(test_output SOURCES test_output.cpp LIBS bubbly_framework HDF5::HDF5
                nlohmann_json::nlohmann_json)
