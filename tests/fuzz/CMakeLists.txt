# libFuzzer targets, built with -DSLV_FUZZ=ON and clang (CC=clang CXX=clang++). The top level
# instruments all code for coverage and adds -fsanitize=address,undefined.
function(slv_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE slv_model)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

slv_add_fuzzer(fuzz_safetensors fuzz_safetensors.cpp)
slv_add_fuzzer(fuzz_tokenizer fuzz_tokenizer.cpp)
slv_add_fuzzer(fuzz_bundle_config fuzz_bundle_config.cpp)
target_link_libraries(fuzz_bundle_config PRIVATE slv_perception)
slv_add_fuzzer(fuzz_demonstration_manifest fuzz_demonstration_manifest.cpp)
slv_add_fuzzer(fuzz_episode_spec fuzz_episode_spec.cpp)
target_link_libraries(fuzz_episode_spec PRIVATE slv_sim)
slv_add_fuzzer(fuzz_evaluation_result fuzz_evaluation_result.cpp)
target_link_libraries(fuzz_evaluation_result PRIVATE slv_sim)
slv_add_fuzzer(fuzz_image_decode fuzz_image_decode.cpp)
target_link_libraries(fuzz_image_decode PRIVATE slv_perception)
slv_add_fuzzer(fuzz_instruction fuzz_instruction.cpp)
target_link_libraries(fuzz_instruction PRIVATE slv_perception)
slv_add_fuzzer(fuzz_base64 fuzz_base64.cpp)

# The server's parsers of request input (JSON and multipart bodies, state blobs).
foreach(name fuzz_state_blob fuzz_request_json fuzz_request_multipart)
  slv_add_fuzzer(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE slv_server)
endforeach()
