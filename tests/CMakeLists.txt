include(GoogleTest)

# One test binary per area; each is registered with CTest test by test.
function(slv_add_test name)
  add_executable(${name} ${ARGN} ${CMAKE_CURRENT_SOURCE_DIR}/test_main.cpp)
  target_link_libraries(${name} PRIVATE slv_model GTest::gtest GTest::gmock)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

slv_add_test(test_autodiff
  autodiff/test_tape.cpp
  autodiff/test_threads.cpp
  autodiff/test_skinny_gemm.cpp
  autodiff/reference_ops.cpp
  autodiff/gradcheck.cpp
  autodiff/test_gradcheck.cpp
  autodiff/test_ops_elementwise.cpp
  autodiff/test_ops_shape.cpp
  autodiff/test_ops_linear.cpp
  autodiff/test_ops_norm.cpp
  autodiff/test_ops_conv.cpp
  autodiff/test_ops_spatial.cpp
  autodiff/test_ops_lstm.cpp
  autodiff/test_ops_attention.cpp
  autodiff/test_ops_wkv.cpp
  autodiff/test_ops_loss.cpp
  autodiff/test_composed.cpp
)

slv_add_test(test_safetensors io/test_safetensors.cpp io/test_files.cpp)
slv_add_test(test_sha256 io/test_sha256.cpp)
slv_add_test(test_clock_text io/test_clock_text.cpp)
slv_add_test(test_radam optim/test_radam.cpp)
slv_add_test(test_gradient_clip optim/test_gradient_clip.cpp)
slv_add_test(test_tokenizer text/test_tokenizer.cpp)
slv_add_test(test_paraphrase text/test_paraphrase.cpp text/test_instruction_reading.cpp
             text/test_noise_words.cpp)
target_compile_definitions(test_tokenizer PRIVATE SLV_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/text/fixtures")
slv_add_test(test_rwkv rwkv/test_rwkv.cpp)
slv_add_test(test_joint_model slv/test_joint_model.cpp slv/test_error_regression.cpp)
slv_add_test(test_trainer train/test_trainer.cpp train/test_replicas.cpp train/test_lm_trainer.cpp)
slv_add_test(test_dataset train/test_dataset.cpp train/test_demonstrations.cpp)
slv_add_test(test_slv_train tools/test_slv_train.cpp)
target_compile_definitions(test_slv_train PRIVATE SLV_TRAIN_EXE="$<TARGET_FILE:slv-train>"
                           SLV_WORDNET_TEXT_SH="${CMAKE_SOURCE_DIR}/scripts/wordnet-text.sh")
add_dependencies(test_slv_train slv-train)
# The learning proof trains a small model end to end (about 20 s in Release).
# Its label "learning" keeps it out of the sanitizer pass, where it would take
# minutes; `scripts/check.sh --learning` runs it alone.
add_executable(test_learning slv/test_learning.cpp test_main.cpp)
target_link_libraries(test_learning PRIVATE slv_model GTest::gtest GTest::gmock)
gtest_discover_tests(test_learning DISCOVERY_TIMEOUT 60 PROPERTIES LABELS learning)
slv_add_test(test_bundle bundle/test_bundle.cpp)
slv_add_test(test_server server/test_engine.cpp server/test_state_blob.cpp
             server/test_requests.cpp server/test_queue_sessions.cpp)
target_link_libraries(test_server PRIVATE slv_server)
# The real slv-server binary on an ephemeral port, its answers checked against api/openapi.yaml.
find_package(yaml-cpp REQUIRED)
slv_add_test(test_server_http server/test_http.cpp server/test_http_table.cpp
             server/test_http_concurrency.cpp server/openapi_validator.cpp
             server/test_openapi_validator.cpp)
target_link_libraries(test_server_http PRIVATE slv_server yaml-cpp)
target_compile_definitions(test_server_http PRIVATE SLV_SERVER_EXE="$<TARGET_FILE:slv-server>"
                           SLV_OPENAPI_YAML="${CMAKE_SOURCE_DIR}/api/openapi.yaml")
add_dependencies(test_server_http slv-server)
slv_add_test(test_perception perception/test_image.cpp perception/test_colour_names.cpp
             perception/test_mask_predictor.cpp perception/test_mask_fixtures.cpp
             perception/test_prepare_dataset.cpp)
target_link_libraries(test_perception PRIVATE slv_perception PNG::PNG JPEG::JPEG)
target_compile_definitions(test_perception
                           PRIVATE SLV_MASK_FIXTURES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/perception/fixtures")

# The simulator client: success checks, layouts and episode specs on fixed
# states; the scene's physics and kinematics; headless rendering.
slv_add_test(test_sim_tasks sim/test_tasks.cpp sim/test_episode_spec.cpp sim/test_contact_sheet.cpp
             sim/test_evaluation.cpp sim/test_gripper_loop.cpp sim/test_target_noise.cpp)
target_link_libraries(test_sim_tasks PRIVATE slv_sim)
slv_add_test(test_sim_scene sim/test_scene.cpp)
target_link_libraries(test_sim_scene PRIVATE slv_sim)
# Mesa's driver, which EGL loads and unloads again, leaves 112 bytes behind in
# a module the leak checker can then no longer name, so no suppression can
# match it: tests that render run without leak detection (the sanitizer pass
# still checks their memory accesses).
function(slv_add_render_test name)
  add_executable(${name} ${ARGN} test_main.cpp)
  target_link_libraries(${name} PRIVATE slv_sim GTest::gtest GTest::gmock)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endfunction()
slv_add_render_test(test_sim_renderer sim/test_renderer.cpp)
slv_add_render_test(test_sim_collect sim/test_collect.cpp sim/test_reach.cpp)
slv_add_render_test(test_sim_mask_grounding sim/test_mask_grounding.cpp)
slv_add_render_test(test_sim_http_policy sim/test_http_policy.cpp sim/test_evaluation_run.cpp)
target_include_directories(test_sim_http_policy PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_sim_http_policy PRIVATE PkgConfig::HTTPLIB)
target_compile_definitions(test_sim_http_policy PRIVATE SLV_SERVER_EXE="$<TARGET_FILE:slv-server>"
                           SLV_SIM_EXE="$<TARGET_FILE:slv-sim>" SLV_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_sim_http_policy slv-server slv-sim)
# The shipped model end to end: slv-server on models/default and slv-sim eval, one episode per task.
slv_add_render_test(test_default_model sim/test_default_model.cpp)
target_include_directories(test_default_model PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_default_model PRIVATE PkgConfig::HTTPLIB)
target_compile_definitions(test_default_model PRIVATE SLV_SERVER_EXE="$<TARGET_FILE:slv-server>"
                           SLV_SIM_EXE="$<TARGET_FILE:slv-sim>" SLV_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_default_model slv-server slv-sim)
# Traces (slv-sim trace) and the report drawn from them (scripts/report.py). The report runs with
# Debian's interpreter, which has python3-matplotlib, before any other python3 on PATH; without
# matplotlib its tests fail and say so.
find_program(SLV_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(SLV_PYTHON3 python3)
slv_add_render_test(test_sim_trace sim/test_trace.cpp)
target_include_directories(test_sim_trace PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_sim_trace PRIVATE slv_sim_local)
target_compile_definitions(test_sim_trace PRIVATE SLV_SIM_EXE="$<TARGET_FILE:slv-sim>"
                           SLV_SOURCE_DIR="${CMAKE_SOURCE_DIR}" SLV_PYTHON3="${SLV_PYTHON3}")
add_dependencies(test_sim_trace slv-sim)
slv_add_test(test_reach_script sim/test_reach_script.cpp)
target_compile_definitions(test_reach_script PRIVATE SLV_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           SLV_PYTHON3="${SLV_PYTHON3}")

# Writes tests/perception/fixtures/ (not a test: its output is committed).
add_executable(make_mask_fixtures sim/make_mask_fixtures.cpp)
target_link_libraries(make_mask_fixtures PRIVATE slv_sim)
