# Performance figures of the solver layer, registered with Google Benchmark and run by
# `bubbly bench ode` (app/bench.cpp).
add_library(bubbly_bench_ode STATIC ode.cpp)
target_link_libraries(bubbly_bench_ode PUBLIC bubbly_solvers benchmark::benchmark
                                       PRIVATE bubbly_warnings)
