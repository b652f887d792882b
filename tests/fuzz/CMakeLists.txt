# libFuzzer targets, built with -DSLV_FUZZ=ON and clang (CC=clang CXX=clang++). The top level
# already adds -fsanitize=address,undefined to everything.
#
# The code under test is compiled into the target rather than linked from slv_model, so that it
# gets libFuzzer's coverage instrumentation (-fsanitize=fuzzer) and the fuzzer is guided by it.
set(SLV_MODEL_DIR ${PROJECT_SOURCE_DIR}/model)

add_executable(fuzz_safetensors
  fuzz_safetensors.cpp
  ${SLV_MODEL_DIR}/io/safetensors.cpp
  ${SLV_MODEL_DIR}/autodiff/tensor.cpp
)
target_include_directories(fuzz_safetensors PRIVATE ${SLV_MODEL_DIR})
target_link_libraries(fuzz_safetensors PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_options(fuzz_safetensors PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_safetensors PRIVATE -fsanitize=fuzzer)
