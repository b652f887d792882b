# slv_sim: the simulated Panda work cell (MuJoCo), headless rendering (EGL),
# inverse kinematics, the scripted demonstrator, tasks and their success
# checks, cube layouts, episode specs and the episode runner; and the slv-sim
# tool. Depends on model/ only for shared data formats, never on server/.
# Debian's mujoco CMake package names /usr/include/libqhull_r/, which no
# package installs, and CMake refuses the target: take header and library.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
find_library(MUJOCO_LIBRARY mujoco REQUIRED)
# Debian's split OpenCV packages (core, imgproc, imgcodecs) ship neither a CMake
# package nor a pkg-config file: find the headers and libraries directly.
find_path(OpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
set(OpenCV_LIBS)
foreach(part core imgproc imgcodecs)
  find_library(OpenCV_${part}_LIBRARY opencv_${part} REQUIRED)
  list(APPEND OpenCV_LIBS ${OpenCV_${part}_LIBRARY})
endforeach()
find_package(PkgConfig REQUIRED)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)

add_library(slv_sim
  collect.cpp
  contact_sheet.cpp
  demonstrator.cpp
  episode_spec.cpp
  ik.cpp
  layout.cpp
  renderer.cpp
  runner.cpp
  scene.cpp
  tasks.cpp
)
target_include_directories(slv_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${MUJOCO_INCLUDE_DIR}
                                          ${OpenCV_INCLUDE_DIR})
target_link_libraries(slv_sim
  PUBLIC slv_model Eigen3::Eigen nlohmann_json::nlohmann_json ${MUJOCO_LIBRARY}
  PUBLIC ${OpenCV_LIBS}
  PRIVATE PkgConfig::EGL)
target_compile_definitions(slv_sim PUBLIC SLV_SIM_ASSETS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/assets")

# The simulator's command line.
add_executable(slv-sim tools/slv_sim.cpp)
target_link_libraries(slv-sim PRIVATE slv_sim)
