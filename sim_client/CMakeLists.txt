# slv_sim: the simulated Panda scene, tasks and their success checks, cube
# layouts. Depends on model/ only for shared data formats, never on server/.
add_library(slv_sim
  episode_spec.cpp
  layout.cpp
  tasks.cpp
)
target_include_directories(slv_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(slv_sim PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
