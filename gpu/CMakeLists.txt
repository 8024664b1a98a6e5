# The CUDA backend: the same law and integrator headers instantiated in kernels.
# Built when BUBBLY_ENABLE_CUDA is on (nvcc found); nothing outside gpu/ includes CUDA headers.
add_library(bubbly_gpu STATIC device.cu)
target_link_libraries(bubbly_gpu PUBLIC bubbly_physics bubbly_solvers)
target_include_directories(bubbly_gpu PUBLIC ${CMAKE_CUDA_TOOLKIT_INCLUDE_DIRECTORIES})
