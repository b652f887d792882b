cmake_minimum_required(VERSION 3.25)
project(slv LANGUAGES CXX VERSION 0.1.0)

# Options. Release with -O3 is the default build; -march=native is on for local
# builds and switched off for portable binaries such as the container image.
option(SLV_NATIVE "Compile with -march=native" ON)
option(SLV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SLV_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(SLV_BENCH "Build the Google Benchmark binaries" ON)
option(SLV_TESTS "Build the tests" ON)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

add_compile_options(-Wall -Wextra)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12's avx512fintrin.h initialises registers as `__m512 __Y = __Y;`, which
  # it then reports as (maybe-)uninitialised wherever Eigen's AVX-512 packet
  # code is inlined (GCC bug 105593, fixed in GCC 13).
  add_compile_options(-Wno-maybe-uninitialized -Wno-uninitialized)
endif()
if(SLV_NATIVE)
  add_compile_options(-march=native)
endif()
if(SLV_SANITIZE OR SLV_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SLV_FUZZ)
  # Coverage instrumentation for all code; each fuzz target links libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(OpenMP REQUIRED)
# Debian's split OpenCV packages (core, imgproc) ship neither a CMake package nor a pkg-config
# file: find the headers and libraries directly. Images are decoded with libpng and libjpeg-turbo,
# not OpenCV's imgcodecs, whose dependencies (GDAL among them) would fill most of a server image.
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_path(OpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
set(OpenCV_LIBS)
foreach(part core imgproc)
  find_library(OpenCV_${part}_LIBRARY opencv_${part} REQUIRED)
  list(APPEND OpenCV_LIBS ${OpenCV_${part}_LIBRARY})
endforeach()

# cpp-httplib's compile flags must come from pkg-config: without -DCPPHTTPLIB_OPENSSL_SUPPORT its
# Request has another layout than the one Debian's .so was built with.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

add_subdirectory(model)
add_subdirectory(sim_client)
add_subdirectory(server)

if(SLV_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SLV_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(SLV_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
