add_subdirectory(train)  # pivot_train: precondition dataset, libtorch model and training
# The build's identity for every log's pivot.RunInfo (build_info.hpp): compiler, build type and
# the git commit at configure time (read locally; a new commit moves .git/logs/HEAD, which
# reconfigures, so only build_info.cpp recompiles).
set(PIVOT_GIT_COMMIT "")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} rev-parse HEAD
    OUTPUT_VARIABLE PIVOT_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(EXISTS ${PROJECT_SOURCE_DIR}/.git/logs/HEAD)
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/.git/logs/HEAD)
  endif()
endif()
configure_file(pivot/build_info.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp @ONLY)

# The pivot command line.
add_executable(pivot
  pivot/main.cpp
  pivot/cmd_log.cpp
  pivot/cmd_demo.cpp
  pivot/cmd_sim.cpp
  pivot/cmd_push.cpp
  pivot/cmd_perceive.cpp
  pivot/cmd_skill.cpp
  pivot/cmd_datagen.cpp
  pivot/cmd_run.cpp
  pivot/cmd_replay.cpp
  pivot/run_log.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp
)
# The planner's in-process scorer (the SIMD engine), shared with bench_tasks.
add_library(pivot_engine_scorer STATIC pivot/engine_scorer.cpp)
target_include_directories(pivot_engine_scorer PUBLIC pivot)
target_link_libraries(pivot_engine_scorer PUBLIC pivot_core PRIVATE pivot_inference pivot_logs)
pivot_target_defaults(pivot_engine_scorer)
target_link_libraries(pivot PRIVATE pivot_logs pivot_schemas pivot_sim pivot_core pivot_ipopt_clock
  pivot_engine_scorer CLI11::CLI11)
pivot_target_defaults(pivot)
target_compile_definitions(pivot PRIVATE PIVOT_VERSION="${PROJECT_VERSION}")
set_target_properties(pivot PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# `pivot run --server` runs pivot-run beside it: the task loop with the DDS client as its scorer.
add_executable(pivot_run_cli pivot/run_main.cpp pivot/cmd_run.cpp pivot/run_log.cpp pivot/dds_scorer.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)
target_link_libraries(pivot_run_cli PRIVATE pivot_logs pivot_schemas pivot_sim pivot_core
  pivot_ipopt_clock pivot_engine_scorer pivot_serve CLI11::CLI11)
pivot_target_defaults(pivot_run_cli)
target_compile_definitions(pivot_run_cli PRIVATE PIVOT_VERSION="${PROJECT_VERSION}" PIVOT_RUN_WITH_DDS)
set_target_properties(pivot_run_cli PROPERTIES OUTPUT_NAME pivot-run
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# `pivot-dds serve` / `pivot-dds score` (also run as `pivot serve` / `pivot score`): the command
# line of the precondition server (inference/dds), a binary of its own so that `pivot` links
# neither Fast DDS nor libtorch.
add_executable(pivot_dds pivot/dds_main.cpp pivot/cmd_serve.cpp)
target_link_libraries(pivot_dds PRIVATE pivot_serve pivot_inference CLI11::CLI11 Threads::Threads)
set_target_properties(pivot_dds PROPERTIES OUTPUT_NAME pivot-dds
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
pivot_target_defaults(pivot_dds)

# `pivot train` runs pivot-train beside it (libtorch stays out of `pivot`), as `pivot serve` and
# `pivot score` run pivot-dds.
add_executable(pivot_train_cli pivot/train_main.cpp pivot/cmd_train.cpp)
target_link_libraries(pivot_train_cli PRIVATE pivot_train CLI11::CLI11)
pivot_target_defaults(pivot_train_cli)
set_target_properties(pivot_train_cli PROPERTIES OUTPUT_NAME pivot-train
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

if(PIVOT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
