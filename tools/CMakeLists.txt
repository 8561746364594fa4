# The pivot command line.
add_executable(pivot
  pivot/main.cpp
  pivot/cmd_log.cpp
  pivot/cmd_demo.cpp
  pivot/cmd_sim.cpp
  pivot/cmd_push.cpp
  pivot/cmd_perceive.cpp
)
target_link_libraries(pivot PRIVATE pivot_logs pivot_schemas pivot_sim pivot_core CLI11::CLI11)
pivot_target_defaults(pivot)
target_compile_definitions(pivot PRIVATE PIVOT_VERSION="${PROJECT_VERSION}")
set_target_properties(pivot PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

if(PIVOT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
