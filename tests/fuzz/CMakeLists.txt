# pivot's libFuzzer targets: a project of its own, configured apart from the main build and built
# with clang (tools/fuzz.sh does both), so nothing else is rebuilt with clang. Each target compiles
# the sources of the reader it fuzzes, with ASan, UBSan and coverage instrumentation.
cmake_minimum_required(VERSION 3.25)
project(pivot_fuzz LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): configure with "
                      "-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
endif()

get_filename_component(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(SAN -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_compile_options(-g -O1 -fsanitize=fuzzer-no-link ${SAN} -Wall -Wextra -Werror)
add_link_options(${SAN})

find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(nlohmann_json REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)

# The readers under test, built from the project's own sources.
add_library(fuzz_logs STATIC
  ${ROOT}/logs/src/crc32.cpp ${ROOT}/logs/src/compression.cpp ${ROOT}/logs/src/mcap_codec.cpp
  ${ROOT}/logs/src/mcap_chunk.cpp ${ROOT}/logs/src/mcap_writer.cpp
  ${ROOT}/logs/src/mcap_stream_reader.cpp ${ROOT}/logs/src/mcap_reader.cpp
  ${ROOT}/logs/src/mcap_tools.cpp)
target_include_directories(fuzz_logs PUBLIC ${ROOT}/logs/include PRIVATE ${ROOT}/logs/src)
target_link_libraries(fuzz_logs PRIVATE PkgConfig::ZSTD PkgConfig::LZ4)

add_library(fuzz_sim STATIC
  ${ROOT}/sim/src/scene.cpp ${ROOT}/sim/src/scene_file.cpp ${ROOT}/sim/src/shapes.cpp
  ${ROOT}/sim/src/robot.cpp ${ROOT}/sim/src/camera_model.cpp)
target_include_directories(fuzz_sim PUBLIC ${ROOT}/sim/include ${ROOT}/core/include
  PRIVATE ${ROOT}/sim/src)
target_compile_definitions(fuzz_sim PUBLIC PIVOT_SIM_DATA_DIR="${ROOT}/sim/data")
target_link_libraries(fuzz_sim PUBLIC fuzz_logs Eigen3::Eigen
  PRIVATE urdfdom::urdfdom_model nlohmann_json::nlohmann_json)

function(pivot_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

pivot_fuzzer(fuzz_mcap SOURCES fuzz_mcap.cpp LIBS fuzz_logs)
pivot_fuzzer(fuzz_cloud SOURCES fuzz_cloud.cpp ${ROOT}/core/src/point_cloud_io.cpp LIBS fuzz_logs Eigen3::Eigen)
target_include_directories(fuzz_cloud PRIVATE ${ROOT}/core/include)
pivot_fuzzer(fuzz_scene SOURCES fuzz_scene.cpp LIBS fuzz_sim)
pivot_fuzzer(fuzz_urdf SOURCES fuzz_urdf.cpp LIBS fuzz_sim)
pivot_fuzzer(fuzz_weights SOURCES fuzz_weights.cpp ${ROOT}/inference/src/weights.cpp
  LIBS fuzz_logs nlohmann_json::nlohmann_json)
target_include_directories(fuzz_weights PRIVATE ${ROOT}/inference/include)
