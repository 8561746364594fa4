cmake_minimum_required(VERSION 3.25)
project(pivot VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
include(GNUInstallDirs)  # the install layout: bin, lib, include, share/pivot (docs/install.md)

option(PIVOT_BUILD_TESTS "Build pivot's tests" ON)
option(PIVOT_BUILD_BENCHMARKS "Build pivot's benchmarks (tools/bench)" ON)

# Dependencies: Debian packages, installed by tools/setup.sh (docs/dependencies.md says why each).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(Protobuf REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(PNG REQUIRED)
find_package(fcl 0.7 REQUIRED)  # sim: pick-and-place collision checks
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET GLOBAL osmesa)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET GLOBAL ipopt)
# core perception: PCL's filters (through pkg-config, which leaves out the VTK that PCL's CMake
# package loads) and OpenCV's image processing, each inside one .cpp (docs/dependencies.md).
pkg_check_modules(PCL REQUIRED IMPORTED_TARGET GLOBAL pcl_common pcl_filters pcl_search pcl_kdtree pcl_io)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)

# Our own targets build warning-free; third-party headers come in as SYSTEM includes.
function(pivot_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
endfunction()

# The shipped precondition model: the default of the main job, `pivot run` and `pivot serve`
# (inference/models/README.md), here in the source tree; installed programs find it under
# share/pivot/models (inference/src/default_model.cpp).
set(PIVOT_DEFAULT_MODEL "${PROJECT_SOURCE_DIR}/inference/models/precondition_skill_medium.pvw")

add_subdirectory(logs)
add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(inference)
add_subdirectory(tools)

include(cmake/install.cmake)  # `cmake --install` and the CMake package (docs/install.md)
include(cmake/package.cmake)  # `cpack -G DEB`

if(PIVOT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
