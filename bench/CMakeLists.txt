# Benchmarks are built but never run by the tests: build/bench/bench_kernels, bench_model,
# bench_perception.
foreach(name bench_kernels bench_model)
  add_executable(${name} ${name}.cpp bench_main.cpp)
  target_link_libraries(${name} PRIVATE slv_model benchmark::benchmark)
endforeach()
add_executable(bench_perception bench_perception.cpp bench_main.cpp)
target_link_libraries(bench_perception PRIVATE slv_perception benchmark::benchmark)
target_compile_definitions(bench_perception
                           PRIVATE SLV_MASK_FIXTURES_DIR="${CMAKE_SOURCE_DIR}/tests/perception/fixtures")
