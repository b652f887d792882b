# slv_server: the inference server. Below HTTP: the engine (model calls and the conversions
# around them), request parsing, state blobs, the inference queue, sessions, metrics and the
# socket-free Service; above it the cpp-httplib adapter and the slv-server binary.
# PkgConfig::HTTPLIB comes from the top level, with the flags pkg-config gives.

# The API description, compiled in for GET /openapi.yaml.
file(READ ${CMAKE_SOURCE_DIR}/api/openapi.yaml SLV_OPENAPI_YAML)
configure_file(openapi.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/openapi.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/api/openapi.yaml)

add_library(slv_server
  engine.cpp
  http_server.cpp
  inference_queue.cpp
  metrics.cpp
  requests.cpp
  service.cpp
  sessions.cpp
  state_blob.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/openapi.cpp
)
target_include_directories(slv_server PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(slv_server PUBLIC slv_perception PkgConfig::HTTPLIB)

add_executable(slv-server main.cpp)
target_link_libraries(slv-server PRIVATE slv_server)
