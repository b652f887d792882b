# Benchmarks are built but never run by the tests: build/bench/bench_kernels, build/bench/bench_model.
foreach(name bench_kernels bench_model)
  add_executable(${name} ${name}.cpp bench_main.cpp)
  target_link_libraries(${name} PRIVATE slv_model benchmark::benchmark)
endforeach()
