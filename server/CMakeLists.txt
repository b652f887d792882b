# slv_server: the inference server's parts below HTTP (the engine: model calls and the
# conversions around them).
add_library(slv_server
  base64.cpp
  engine.cpp
  inference_queue.cpp
  requests.cpp
  sessions.cpp
  state_blob.cpp
)
target_include_directories(slv_server PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(slv_server PUBLIC slv_perception)
