# The bubbly command: the only code that knows about the command line.
add_executable(bubbly main.cpp bench.cpp)
target_link_libraries(bubbly PRIVATE bubbly_framework bubbly_warnings CLI11::CLI11
                                     benchmark::benchmark OpenMP::OpenMP_CXX)
if(TARGET bubbly_bench_ode)
  target_link_libraries(bubbly PRIVATE bubbly_bench_ode)
  target_compile_definitions(bubbly PRIVATE BUBBLY_HAVE_ODE_BENCH=1)
endif()
