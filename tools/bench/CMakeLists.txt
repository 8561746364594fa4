# Benchmarks: results go to docs/benchmarks.md with date, machine and command.
add_executable(bench_mcap bench_mcap.cpp)
target_link_libraries(bench_mcap PRIVATE pivot_logs PkgConfig::ZSTD PkgConfig::LZ4)
target_include_directories(bench_mcap PRIVATE ${CMAKE_SOURCE_DIR}/logs/src)
pivot_target_defaults(bench_mcap)

add_executable(bench_depth bench_depth.cpp)
target_link_libraries(bench_depth PRIVATE pivot_sim embree)
pivot_target_defaults(bench_depth)

add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE pivot_sim)
pivot_target_defaults(bench_render)

add_executable(bench_perception bench_perception.cpp)
target_link_libraries(bench_perception PRIVATE pivot_sim pivot_core)
pivot_target_defaults(bench_perception)

add_executable(bench_inference bench_inference.cpp)
target_link_libraries(bench_inference PRIVATE pivot_inference Threads::Threads)
pivot_target_defaults(bench_inference)

add_executable(bench_physics bench_physics.cpp)
target_link_libraries(bench_physics PRIVATE pivot_sim)
pivot_target_defaults(bench_physics)

add_executable(bench_pick_place bench_pick_place.cpp)  # grasps, placements, executions (docs/pick_place.md)
target_link_libraries(bench_pick_place PRIVATE pivot_sim pivot_core)
pivot_target_defaults(bench_pick_place)

add_executable(bench_libtorch bench_libtorch.cpp)  # libtorch fp32 forward, stock and fairly set up
target_link_libraries(bench_libtorch PRIVATE pivot_train)
pivot_target_defaults(bench_libtorch)

add_executable(bench_serve bench_serve.cpp)  # the precondition server over DDS vs in-process
# The echo service (--servers echo) uses the server's internal participant and QoS set-up.
target_link_libraries(bench_serve PRIVATE pivot_serve pivot_dds_types)
target_include_directories(bench_serve PRIVATE ${CMAKE_SOURCE_DIR}/inference/dds/src)
target_compile_definitions(bench_serve PRIVATE PIVOT_DDS_BINARY="$<TARGET_FILE:pivot_dds>")
add_dependencies(bench_serve pivot_dds)
pivot_target_defaults(bench_serve)

add_executable(bench_hfvc bench_hfvc.cpp)  # HFVC synthesis per control step (Ipopt)
target_link_libraries(bench_hfvc PRIVATE pivot_core pivot_ipopt_clock)
target_include_directories(bench_hfvc PRIVATE ${CMAKE_SOURCE_DIR}/tests)
pivot_target_defaults(bench_hfvc)

add_executable(bench_skill bench_skill.cpp)  # HFVC skill executions per minute, success per type
target_link_libraries(bench_skill PRIVATE pivot_sim pivot_core pivot_ipopt_clock)
pivot_target_defaults(bench_skill)

add_executable(bench_datagen bench_datagen.cpp)  # data generation end to end, 1 and 2 processes
target_link_libraries(bench_datagen PRIVATE pivot_sim pivot_ipopt_clock)
pivot_target_defaults(bench_datagen)

add_executable(bench_tasks bench_tasks.cpp)  # the task suite: success per planner mode and segment
target_link_libraries(bench_tasks PRIVATE pivot_sim pivot_core pivot_engine_scorer pivot_ipopt_clock)
pivot_target_defaults(bench_tasks)
