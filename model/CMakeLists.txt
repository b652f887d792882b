# slv_model: tensors and autodiff, optimisers, model I/O (no HTTP, no MuJoCo).
add_library(slv_model
  autodiff/tensor.cpp
  autodiff/tape.cpp
  autodiff/ops_elementwise.cpp
  autodiff/ops_shape.cpp
  autodiff/ops_linear.cpp
  autodiff/skinny_gemm.cpp
  autodiff/ops_norm.cpp
  autodiff/conv_direct.cpp
  autodiff/ops_conv.cpp
  autodiff/ops_spatial.cpp
  autodiff/ops_lstm.cpp
  autodiff/ops_attention.cpp
  autodiff/ops_wkv.cpp
  autodiff/ops_loss.cpp
  optim/radam.cpp
  optim/gradient_clip.cpp
  io/safetensors.cpp
  io/sha256.cpp
  io/base64.cpp
  io/files.cpp
  text/unicode.cpp
  text/pretokenize.cpp
  text/added_tokens.cpp
  text/tokenizer.cpp
  text/bpe_train.cpp
  text/paraphrase.cpp
  text/noise_words.cpp
  text/instruction_reading.cpp
  nn/parameters.cpp
  rwkv/rwkv.cpp
  rwkv/checkpoint.cpp
  nn/layers.cpp
  satrrnn/satrrnn.cpp
  slv/shared_latent.cpp
  slv/joint_model.cpp
  slv/error_regression.cpp
  bundle/config_json.cpp
  bundle/bundle.cpp
  train/trainer.cpp
  train/replicas.cpp
  train/length_batches.cpp
  train/lm_trainer.cpp
  train/training_state.cpp
  train/dataset.cpp
  train/demonstrations.cpp
  rwkv/sentences.cpp
)
target_include_directories(slv_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(slv_model PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)

# slv_perception: images (libpng, libjpeg-turbo, OpenCV's resize) and the mask predictor
# (OpenCV), apart from slv_model so that the model itself needs no image library.
add_library(slv_perception
  perception/colour_names.cpp
  perception/image.cpp
  perception/image_codecs.cpp
  perception/mask_predictor.cpp
  perception/prepare_dataset.cpp
  perception/regions.cpp
)
target_include_directories(slv_perception PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${OpenCV_INCLUDE_DIR})
target_link_libraries(slv_perception PUBLIC slv_model ${OpenCV_LIBS} PRIVATE PNG::PNG JPEG::JPEG)

# The training pipeline's command line.
add_executable(slv-train tools/slv_train.cpp tools/data_commands.cpp tools/joint_command.cpp
                         tools/epochs.cpp tools/progress.cpp)
target_link_libraries(slv-train PRIVATE slv_perception)
