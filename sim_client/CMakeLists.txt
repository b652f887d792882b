# slv_sim: the simulated Panda work cell (MuJoCo), headless rendering (EGL),
# inverse kinematics, the scripted demonstrator, tasks and their success
# checks, cube layouts, episode specs and the episode runner; and the slv-sim
# tool. Depends on model/ only for shared data formats, never on server/ (but for
# slv_sim_local below).
# Debian's mujoco CMake package names /usr/include/libqhull_r/, which no
# package installs, and CMake refuses the target: take header and library.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
find_library(MUJOCO_LIBRARY mujoco REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)

add_library(slv_sim
  collect.cpp
  contact_sheet.cpp
  demonstrator.cpp
  episode_spec.cpp
  evaluation.cpp
  evaluation_report.cpp
  http_policy.cpp
  ik.cpp
  layout.cpp
  renderer.cpp
  runner.cpp
  scene.cpp
  tasks.cpp
)
target_include_directories(slv_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${MUJOCO_INCLUDE_DIR})
# OpenCV (contact sheets) comes with slv_perception.
target_link_libraries(slv_sim
  PUBLIC slv_model slv_perception Eigen3::Eigen nlohmann_json::nlohmann_json ${MUJOCO_LIBRARY}
  PRIVATE PkgConfig::EGL PkgConfig::HTTPLIB)
target_compile_definitions(slv_sim PUBLIC SLV_SIM_ASSETS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/assets")

# slv_sim_local: the learned policy in process and the traces of its episodes (`slv-sim trace`),
# the one part here that runs the server's engine, so that a trace shows exactly what slv-server
# computes. Kept apart so that slv_sim itself stays free of server/.
add_library(slv_sim_local local_policy.cpp trace.cpp)
target_link_libraries(slv_sim_local PUBLIC slv_sim slv_server)

# The simulator's command line.
add_executable(slv-sim tools/slv_sim.cpp)
target_link_libraries(slv-sim PRIVATE slv_sim slv_sim_local)
