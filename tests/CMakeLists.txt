# One test executable per source file under test; logs tests also run under ASan/UBSan.
find_package(GTest REQUIRED)

set(PIVOT_TEST_LOG_DIR ${CMAKE_BINARY_DIR}/test-logs)
file(MAKE_DIRECTORY ${PIVOT_TEST_LOG_DIR} ${CMAKE_BINARY_DIR}/test-scratch)
get_filename_component(PIVOT_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)

function(pivot_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    PIVOT_TEST_LOG_DIR="${PIVOT_TEST_LOG_DIR}"
    PIVOT_SHARED_DIR="${PIVOT_SHARED_DIR}"
    PIVOT_BINARY="$<TARGET_FILE:pivot>"
    PIVOT_TEST_SCRATCH_DIR="${CMAKE_BINARY_DIR}/test-scratch")
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/logs/src ${CMAKE_CURRENT_SOURCE_DIR})
  pivot_target_defaults(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
endfunction()

# Sanitizer builds: the library under test and the test itself are built with ASan and UBSan.
pivot_test(test_crc32 SOURCES logs/test_crc32.cpp LIBS pivot_logs_asan LABELS logs)
pivot_test(test_mcap_roundtrip SOURCES logs/test_mcap_roundtrip.cpp LIBS pivot_logs_asan nlohmann_json::nlohmann_json LABELS logs)
pivot_test(test_mcap_malformed SOURCES logs/test_mcap_malformed.cpp LIBS pivot_logs_asan nlohmann_json::nlohmann_json LABELS logs)
pivot_test(test_mcap_conformance SOURCES logs/test_mcap_conformance.cpp LIBS pivot_logs_asan nlohmann_json::nlohmann_json LABELS logs)
pivot_test(test_mcap_tools SOURCES logs/test_mcap_tools.cpp LIBS pivot_logs_asan nlohmann_json::nlohmann_json LABELS logs)
pivot_test(test_mcap_regressions SOURCES logs/test_mcap_regressions.cpp LIBS pivot_logs_asan nlohmann_json::nlohmann_json LABELS logs)
pivot_test(test_mcap_kill SOURCES logs/test_mcap_kill.cpp LIBS pivot_logs nlohmann_json::nlohmann_json LABELS logs)
pivot_test(test_recorder SOURCES logs/test_recorder.cpp LIBS pivot_schemas nlohmann_json::nlohmann_json LABELS logs)
pivot_test(test_mcap_merge SOURCES logs/test_mcap_merge.cpp LIBS pivot_logs_asan nlohmann_json::nlohmann_json LABELS logs)
add_dependencies(test_mcap_kill pivot)
# Content hashes for RunInfo and the log comparison behind `pivot replay` and `pivot log diff`.
pivot_test(test_sha256 SOURCES logs/test_sha256.cpp LIBS pivot_logs_asan LABELS logs)
pivot_test(test_log_diff SOURCES logs/test_log_diff.cpp LIBS pivot_schemas LABELS logs)
# The run-time lookup of the data (the URDF folder, the shipped model): docs/install.md.
pivot_test(test_data_dir SOURCES logs/test_data_dir.cpp LIBS pivot_sim pivot_inference LABELS logs)

# Perception.
pivot_test(test_perception SOURCES core/test_perception.cpp LIBS pivot_core LABELS core)
pivot_test(test_tsdf SOURCES core/test_tsdf.cpp LIBS pivot_core LABELS core)
pivot_test(test_point_cloud_io SOURCES core/test_point_cloud_io.cpp LIBS pivot_core pivot_sim PkgConfig::PCL LABELS core)
pivot_test(test_perception_workspace SOURCES core/test_perception_workspace.cpp LIBS pivot_core pivot_sim LABELS core)

# The HFVC skill.
pivot_test(test_skill_parameters SOURCES core/test_skill_parameters.cpp LIBS pivot_core pivot_sim LABELS core)
pivot_test(test_planner SOURCES core/test_planner.cpp LIBS pivot_core LABELS core)
pivot_test(test_parameter_encoding SOURCES core/test_parameter_encoding.cpp LIBS pivot_core LABELS core)
pivot_test(test_pick_place SOURCES core/test_pick_place.cpp LIBS pivot_core LABELS core)
pivot_test(test_hfvc SOURCES core/test_hfvc.cpp LIBS pivot_core pivot_ipopt_clock LABELS core)
pivot_test(test_hfvc_shelf SOURCES core/test_hfvc_shelf.cpp core/test_hfvc_execution.cpp
  core/test_hfvc_force_qp.cpp
  LIBS pivot_core pivot_ipopt_clock
  LABELS core)
target_include_directories(test_hfvc_shelf PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
# pivot's dense LDLᵀ, Ipopt through it against Ipopt through MUMPS, and the coarse Ipopt clock.
pivot_test(test_ipopt SOURCES core/test_dense_ldlt.cpp core/test_ipopt_clock.cpp
  LIBS pivot_core pivot_ipopt_clock PkgConfig::IPOPT LABELS core)
target_include_directories(test_ipopt PRIVATE ${PROJECT_SOURCE_DIR}/core/src)

# The simulator.
pivot_test(test_scene SOURCES sim/test_scene.cpp LIBS pivot_sim nlohmann_json::nlohmann_json LABELS sim)
pivot_test(test_robot SOURCES sim/test_robot.cpp LIBS pivot_sim urdfdom::urdfdom_model LABELS sim)
target_compile_definitions(test_robot PRIVATE PIVOT_SIM_DATA_DIR="${CMAKE_SOURCE_DIR}/sim/data")
pivot_test(test_depth_camera SOURCES sim/test_depth_camera.cpp LIBS pivot_sim embree LABELS sim)
pivot_test(test_point_cloud SOURCES sim/test_point_cloud.cpp LIBS pivot_sim embree LABELS sim)
pivot_test(test_render SOURCES sim/test_render.cpp LIBS pivot_sim PkgConfig::OSMESA PNG::PNG LABELS sim)
pivot_test(test_capture SOURCES sim/test_capture.cpp LIBS pivot_sim pivot_schemas LABELS sim)
pivot_test(test_perception_stress SOURCES sim/test_perception_stress.cpp LIBS pivot_sim LABELS sim core)
pivot_test(test_physics SOURCES sim/test_physics.cpp LIBS pivot_sim LABELS sim)
pivot_test(test_contact SOURCES sim/test_contact.cpp LIBS pivot_sim LABELS sim)
pivot_test(test_physics_log SOURCES sim/test_physics_log.cpp LIBS pivot_sim pivot_proto LABELS sim)
pivot_test(test_skill_robot SOURCES sim/test_skill_robot.cpp LIBS pivot_sim pivot_schemas pivot_proto
  pivot_ipopt_clock LABELS sim)
pivot_test(test_plot SOURCES sim/test_plot.cpp LIBS pivot_sim LABELS sim)
pivot_test(test_task SOURCES sim/test_task.cpp LIBS pivot_sim pivot_schemas pivot_proto
  pivot_ipopt_clock pivot_engine_scorer pivot_inference LABELS sim planner)
target_include_directories(test_task PRIVATE ${PROJECT_SOURCE_DIR}/sim/src)
pivot_test(test_pick_place_sim SOURCES sim/test_pick_place_sim.cpp LIBS pivot_sim LABELS sim)
# Data generation (issue 20): shards, resumption, workers, merge, statistics.
pivot_test(test_datagen SOURCES sim/test_datagen.cpp LIBS pivot_sim pivot_schemas pivot_proto
  pivot_ipopt_clock nlohmann_json::nlohmann_json LABELS sim datagen)
pivot_test(test_datagen_stats SOURCES sim/test_datagen_stats.cpp LIBS pivot_sim LABELS sim datagen)
# The force QP's verdicts on sampled executions against a second solver (Ipopt with MUMPS).
pivot_test(test_skill_force_feasibility SOURCES sim/test_skill_force_feasibility.cpp
  LIBS pivot_sim pivot_ipopt_clock PkgConfig::IPOPT LABELS sim)

# Logs written by the tests above are read back by the MCAP project's own TypeScript reader.
set_tests_properties(test_mcap_roundtrip test_mcap_kill test_recorder test_mcap_merge test_capture test_physics_log test_skill_robot test_datagen test_task PROPERTIES FIXTURES_SETUP test_logs)
add_test(NAME node_independent_reader
  COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/node/read_logs.mjs ${PIVOT_TEST_LOG_DIR})
set_tests_properties(node_independent_reader PROPERTIES FIXTURES_REQUIRED test_logs LABELS logs)
# The viewer layout in docs/foxglove names only topics and fields a real run log has (the golden
# run log, read with the same independent reader).
add_test(NAME node_layout
  COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/node/check_layout.mjs
          ${CMAKE_SOURCE_DIR}/docs/foxglove/pivot-run.layout.json
          ${CMAKE_CURRENT_SOURCE_DIR}/golden/run.mcap)
set_tests_properties(node_layout PROPERTIES LABELS logs)

# The command line: help works, errors are one line and non-zero.
add_test(NAME cli_help COMMAND pivot --help)
add_test(NAME cli_log_help COMMAND pivot log info --help)
set_tests_properties(cli_help cli_log_help PROPERTIES PASS_REGULAR_EXPRESSION "Usage")
# `pivot replay` and `pivot log diff`: determinism, an altered log, bad logs (issue 22).
pivot_test(test_replay SOURCES tools/test_replay.cpp LIBS pivot_schemas LABELS logs)
add_dependencies(test_replay pivot)
# The golden logs (tests/golden/README.md) replayed bit for bit; regenerate.sh remakes them.
add_test(NAME golden_replay COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden/replay_golden.sh
  $<TARGET_FILE:pivot> ${CMAKE_CURRENT_SOURCE_DIR}/golden ${CMAKE_BINARY_DIR}/test-scratch/golden)
set_tests_properties(golden_replay PROPERTIES LABELS logs PASS_REGULAR_EXPRESSION "golden_replay_ok")
add_test(NAME cli_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/cli_errors.sh $<TARGET_FILE:pivot> ${CMAKE_BINARY_DIR}/test-scratch/cli)
# The regression inputs (../shared/regressions) through the command: one line, bounded time and memory.
add_test(NAME cli_regressions COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/cli_regressions.sh $<TARGET_FILE:pivot> ${PIVOT_SHARED_DIR} ${CMAKE_BINARY_DIR}/test-scratch/cli_regressions)
set_tests_properties(cli_regressions PROPERTIES PASS_REGULAR_EXPRESSION "cli_regressions: ([0-9]+ passed, 0 failed|skipped)" LABELS logs)
add_test(NAME cli_demo COMMAND sh -c "$<TARGET_FILE:pivot> demo --out ${PIVOT_TEST_LOG_DIR}/demo.mcap --png-dir ${CMAKE_BINARY_DIR}/test-scratch/demo && $<TARGET_FILE:pivot> log validate ${PIVOT_TEST_LOG_DIR}/demo.mcap && $<TARGET_FILE:pivot> log cat ${PIVOT_TEST_LOG_DIR}/demo.mcap --topic /truth/object")
set_tests_properties(cli_demo PROPERTIES PASS_REGULAR_EXPRESSION "/truth/object .*orientation" FIXTURES_SETUP test_logs)
# The task loop from the command line: a sampled task, its log validated (and read by the Node reader).
add_test(NAME cli_run COMMAND sh -c "$<TARGET_FILE:pivot> run --seed 2 --max-skills 3 --out ${PIVOT_TEST_LOG_DIR}/run.mcap --png-dir ${CMAKE_BINARY_DIR}/test-scratch/run && $<TARGET_FILE:pivot> log validate ${PIVOT_TEST_LOG_DIR}/run.mcap && test -s ${CMAKE_BINARY_DIR}/test-scratch/run/round_0.png")
set_tests_properties(cli_run PROPERTIES PASS_REGULAR_EXPRESSION "round 0: plan .*task (succeeded|failed): .*valid" FIXTURES_SETUP test_logs LABELS planner)
add_test(NAME cli_sim_push COMMAND sh -c "$<TARGET_FILE:pivot> sim push --seed 3 --duration 1 --out ${PIVOT_TEST_LOG_DIR}/sim_push.mcap && $<TARGET_FILE:pivot> log validate ${PIVOT_TEST_LOG_DIR}/sim_push.mcap")
set_tests_properties(cli_sim_push PROPERTIES PASS_REGULAR_EXPRESSION "push: tomato_soup_can moved .*valid" FIXTURES_SETUP test_logs)
# Data generation from the command line: two workers, a rerun that skips the finished shards, the
# merge, the statistics and their plots.
set(PIVOT_DATAGEN_CLI_DIR ${CMAKE_BINARY_DIR}/test-scratch/cli_datagen)
set(PIVOT_DATAGEN_CLI_ARGS --out ${PIVOT_DATAGEN_CLI_DIR}/shards --first-seed 31 --scenes 3 --shard-scenes 2 --params-per-scene 2)
string(JOIN " " PIVOT_DATAGEN_CLI_ARGS ${PIVOT_DATAGEN_CLI_ARGS})
add_test(NAME cli_datagen COMMAND sh -c "rm -rf ${PIVOT_DATAGEN_CLI_DIR} && $<TARGET_FILE:pivot> datagen ${PIVOT_DATAGEN_CLI_ARGS} --workers 2 && $<TARGET_FILE:pivot> datagen ${PIVOT_DATAGEN_CLI_ARGS} && $<TARGET_FILE:pivot> log merge ${PIVOT_TEST_LOG_DIR}/cli_datagen_merged.mcap ${PIVOT_DATAGEN_CLI_DIR}/shards && $<TARGET_FILE:pivot> log validate ${PIVOT_TEST_LOG_DIR}/cli_datagen_merged.mcap && $<TARGET_FILE:pivot> datagen stats ${PIVOT_TEST_LOG_DIR}/cli_datagen_merged.mcap --plots-dir ${PIVOT_DATAGEN_CLI_DIR}/plots && test -s ${PIVOT_DATAGEN_CLI_DIR}/plots/fig8_type.png && test -s ${PIVOT_DATAGEN_CLI_DIR}/plots/fig9_object.png && echo cli_datagen_ok")
set_tests_properties(cli_datagen PROPERTIES LABELS datagen FIXTURES_SETUP test_logs
  PASS_REGULAR_EXPRESSION "2 written, 0 already complete.*0 written, 2 already complete.*merged [0-9]+ messages of 2 logs.*valid.*by parameter type.*wrote 8 plots.*cli_datagen_ok")
# A one-node Slurm cluster runs tools/slurm/datagen.sbatch as a job array (skipped without Slurm).
add_test(NAME slurm_datagen COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/slurm_datagen.sh
  $<TARGET_FILE:pivot> ${CMAKE_SOURCE_DIR}/tools/slurm/datagen.sbatch ${CMAKE_BINARY_DIR}/test-scratch/slurm)
set_tests_properties(slurm_datagen PROPERTIES LABELS "slurm;datagen" SKIP_RETURN_CODE 77 TIMEOUT 400)
# The Kubernetes Indexed Job's command line, run here as the Job controller would run it.
add_test(NAME k8s_manifest COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/k8s_manifest.sh
  $<TARGET_FILE:pivot> ${CMAKE_SOURCE_DIR}/tools/k8s/datagen-job.yaml ${CMAKE_BINARY_DIR}/test-scratch/k8s)
set_tests_properties(k8s_manifest PROPERTIES LABELS datagen PASS_REGULAR_EXPRESSION "k8s_manifest_ok")
# `pivot train|serve|score` run their own binaries; `pivot` itself links neither libtorch nor Fast DDS.
add_test(NAME cli_forwarding COMMAND sh -c "$<TARGET_FILE:pivot> train --help | head -3 && $<TARGET_FILE:pivot> score --help | head -3 && if ldd $<TARGET_FILE:pivot> | grep -E 'libtorch|libc10|fastrtps'; then echo linked; else echo pivot_is_lean; fi")
set_tests_properties(cli_forwarding PROPERTIES PASS_REGULAR_EXPRESSION "train.*score.*pivot_is_lean")

# The inference engine (issue 7): sampling, weight file, kernels per ISA, forward, bad input,
# no allocation after warm-up.
pivot_test(test_inference_sampling SOURCES inference/test_sampling.cpp LIBS pivot_inference LABELS inference)
target_include_directories(test_inference_sampling PRIVATE ${CMAKE_SOURCE_DIR}/inference/src)
pivot_test(test_inference_weights SOURCES inference/test_weights.cpp LIBS pivot_inference LABELS inference)
pivot_test(test_inference_kernels SOURCES inference/test_kernels.cpp LIBS pivot_inference LABELS inference)
target_include_directories(test_inference_kernels PRIVATE ${CMAKE_SOURCE_DIR}/inference/src)
pivot_test(test_inference_engine SOURCES inference/test_engine.cpp LIBS pivot_inference LABELS inference)
pivot_test(test_inference_errors SOURCES inference/test_engine_errors.cpp LIBS pivot_inference LABELS inference)
pivot_test(test_inference_no_alloc SOURCES inference/test_no_alloc.cpp LIBS pivot_inference LABELS inference)

# Training (libtorch): dataset shards, generated dataset, metrics, the torch model against the engine.
pivot_test(test_train_dataset SOURCES train/test_dataset.cpp LIBS pivot_train pivot_schemas pivot_sim pivot_ipopt_clock LABELS train)
pivot_test(test_train_metrics SOURCES train/test_metrics.cpp LIBS pivot_train pivot_sim LABELS train)
pivot_test(test_train_torch_model SOURCES train/test_torch_model.cpp LIBS pivot_train pivot_inference LABELS train)
pivot_test(test_train_trainer SOURCES train/test_trainer.cpp LIBS pivot_train pivot_inference pivot_sim LABELS train)
set(PIVOT_TRAIN_CLI_DIR ${CMAKE_BINARY_DIR}/test-scratch/cli_train)
add_test(NAME cli_train COMMAND sh -c "$<TARGET_FILE:pivot> train --make-dataset ${PIVOT_TRAIN_CLI_DIR}/data --scenes 80 --params-per-scene 3 --shards 2 && $<TARGET_FILE:pivot> train ${PIVOT_TRAIN_CLI_DIR}/data --out ${PIVOT_TRAIN_CLI_DIR}/tiny.pvw --config ${CMAKE_CURRENT_SOURCE_DIR}/train/tiny_config.json --epochs 2 --threads 1 --plots-dir ${PIVOT_TRAIN_CLI_DIR}/plots && test -s ${PIVOT_TRAIN_CLI_DIR}/plots/roc.png && echo cli_train_ok")
# The shipped model on fresh executions of pivot's skill (datagen on seeds it never saw), scored
# with the runtime engine by `pivot train --evaluate`: it measured ROC area 0.80 and balanced
# accuracy 0.70 on these 203 samples (2026-12-24); the bounds leave room for the engine's ISA.
add_test(NAME shipped_model_metrics COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/train/shipped_model_metrics.sh
  $<TARGET_FILE:pivot> ${PIVOT_DEFAULT_MODEL} ${CMAKE_BINARY_DIR}/test-scratch/shipped_model 0.75 0.65)
set_tests_properties(shipped_model_metrics PROPERTIES LABELS "train;datagen" PASS_REGULAR_EXPRESSION "shipped_model_ok")
add_test(NAME cli_train_bad_shard COMMAND sh -c "$<TARGET_FILE:pivot> train ${PIVOT_TRAIN_CLI_DIR}/none.mcap --out ${PIVOT_TRAIN_CLI_DIR}/x.pvw 2>&1; echo rc=$?")
set_tests_properties(cli_train PROPERTIES PASS_REGULAR_EXPRESSION "wrote .*tiny.pvw and plots.*cli_train_ok" LABELS train)
set_tests_properties(cli_train_bad_shard PROPERTIES PASS_REGULAR_EXPRESSION "pivot: error: reading the dataset: [^\n]*none.mcap: no such file[\r\n]+rc=1" LABELS train)

# The precondition server over Fast DDS (issue 8): `pivot-dds serve` in its own process, one DDS
# domain per test; loopback UDP except test_serve_transports (shared memory, UDP on every
# interface).
foreach(t parity load restart bad_requests transports delivery stall)
  pivot_test(test_serve_${t} SOURCES dds/test_serve_${t}.cpp LIBS pivot_serve LABELS dds)
  target_compile_definitions(test_serve_${t} PRIVATE PIVOT_DDS_BINARY="$<TARGET_FILE:pivot_dds>")
  add_dependencies(test_serve_${t} pivot_dds)
endforeach()
set_tests_properties(test_serve_bad_requests PROPERTIES FIXTURES_SETUP dds_model)
pivot_test(test_serve_batcher SOURCES dds/test_serve_batcher.cpp LIBS pivot_serve LABELS dds)
target_include_directories(test_serve_batcher PRIVATE ${CMAKE_SOURCE_DIR}/inference/dds/src)
pivot_test(test_serve_reply_filter SOURCES dds/test_serve_reply_filter.cpp
  LIBS pivot_serve pivot_dds_types LABELS dds)
target_include_directories(test_serve_reply_filter PRIVATE ${CMAKE_SOURCE_DIR}/inference/dds/src)
add_test(NAME cli_serve_score COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dds/cli_serve_score.sh
  $<TARGET_FILE:pivot_dds> ${CMAKE_BINARY_DIR}/test-scratch/dds/bad.pvw 65)
set_tests_properties(cli_serve_score PROPERTIES FIXTURES_REQUIRED dds_model LABELS dds
  PASS_REGULAR_EXPRESSION "cli_serve_score_ok")
# The task loop scored by a running server (pivot-run) plays as the in-process model does.
add_test(NAME cli_run_server COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dds/cli_run_server.sh
  $<TARGET_FILE:pivot> ${CMAKE_SOURCE_DIR}/inference/models/precondition_skill_medium.pvw 97
  ${CMAKE_BINARY_DIR}/test-scratch/run_server)
set_tests_properties(cli_run_server PROPERTIES LABELS "dds;planner" PASS_REGULAR_EXPRESSION "cli_run_server_ok")

# pivot installed and embedded (docs/install.md): `cmake --install` into a scratch prefix, the
# installed programs' data lookup, the example host program built out of tree against the prefix
# and run, then `cpack -G DEB` extracted into a scratch root and the example built against it.
add_test(NAME install_embed COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/install_embed.sh
  ${CMAKE_BINARY_DIR} ${CMAKE_BINARY_DIR}/test-scratch/install_embed 102)
set_tests_properties(install_embed PROPERTIES LABELS install SKIP_RETURN_CODE 77 TIMEOUT 600)
