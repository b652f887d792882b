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
# The server over loopback with its own client (build/bench/bench_server); wrk_step.sh is the
# same with wrk as the load generator.
add_executable(bench_server bench_server.cpp)
target_link_libraries(bench_server PRIVATE slv_server slv_sim)
# It encodes the frames it sends with tests/bgr_png.h, as the HTTP tests do.
target_include_directories(bench_server PRIVATE ${CMAKE_SOURCE_DIR}/tests)
