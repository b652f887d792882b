# Benchmarks are built but never run by the tests: `build/bench/bench_kernels`.
add_executable(bench_kernels bench_kernels.cpp)
target_link_libraries(bench_kernels PRIVATE slv_model benchmark::benchmark)
add_executable(bench_model bench_model.cpp)
target_link_libraries(bench_model PRIVATE slv_model benchmark::benchmark)
