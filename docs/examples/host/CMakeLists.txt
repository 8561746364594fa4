# A host program that embeds pivot through its installed CMake package (docs/install.md). Built
# out of pivot's tree against an install prefix or the Debian package:
#   cmake -S docs/examples/host -B build-host -G Ninja -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.25)
project(pivot_host LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(pivot 0.1 CONFIG REQUIRED)

add_executable(pivot_host main.cpp)
# pivot::ipopt_clock (opt-in) gives Ipopt pivot's cheap clock for the skill checks' force QPs.
target_link_libraries(pivot_host PRIVATE pivot::sim pivot::core pivot::inference pivot::dds
  pivot::ipopt_clock)
# The installed data (the Panda's URDF, the shipped model), as the package found it.
target_compile_definitions(pivot_host PRIVATE PIVOT_HOST_DATA_DIR="${pivot_DATA_DIR}")
target_compile_options(pivot_host PRIVATE -Wall -Wextra -Werror)
