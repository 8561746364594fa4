# pivot_inference: the weight file, sampling and grouping, and the PointNet++ precondition engine
# with its scalar reference kernels and AVX2 / AVX-512 / AVX512-BF16 / AMX-bf16 kernels chosen at
# run time.
add_library(pivot_inference STATIC
  src/sampling.cpp
  src/sampling_avx512.cpp
  src/weights.cpp
  src/cpu.cpp
  src/model.cpp
  src/forward.cpp
  src/engine.cpp
  src/kernels_ref.cpp
  src/kernels_avx2.cpp
  src/kernels_avx512.cpp
  src/kernels_avx512bf16.cpp
  src/kernels_amx.cpp
  src/default_model.cpp
)
add_library(pivot::inference ALIAS pivot_inference)
set_target_properties(pivot_inference PROPERTIES EXPORT_NAME inference)
# Each ISA's kernels are compiled for that ISA only; CPUID picks one at run time. GCC 12 warns
# falsely about its own _mm512_undefined_ps inside the AVX-512 intrinsics, hence the -Wno.
set_source_files_properties(src/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-O3")
set_source_files_properties(src/kernels_avx512.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-mavx512f;-mavx512bw;-mavx512vl;-O3;-Wno-maybe-uninitialized")
set_source_files_properties(src/kernels_avx512bf16.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mavx512bf16;-O3;-Wno-maybe-uninitialized")
set_source_files_properties(src/kernels_amx.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-mavx512f;-mavx512bw;-mavx512vl;-mamx-tile;-mamx-bf16;-mavx512bf16;-O3;-Wno-maybe-uninitialized")
# Sampling must give the contract's indices bit for bit: no fused multiply-add in its distances.
set_source_files_properties(src/sampling.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
set_source_files_properties(src/sampling_avx512.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-O3;-ffp-contract=off;-Wno-maybe-uninitialized")
target_include_directories(pivot_inference
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# The shipped model in the source tree, for a build tree's programs; installed programs find
# share/pivot/models (src/default_model.cpp, docs/install.md).
get_filename_component(PIVOT_DEFAULT_MODEL_DIR ${PIVOT_DEFAULT_MODEL} DIRECTORY)
get_filename_component(PIVOT_DEFAULT_MODEL_FILE ${PIVOT_DEFAULT_MODEL} NAME)
set_source_files_properties(src/default_model.cpp PROPERTIES COMPILE_DEFINITIONS
  "PIVOT_SOURCE_MODEL_DIR=\"${PIVOT_DEFAULT_MODEL_DIR}\";PIVOT_DEFAULT_MODEL_FILE=\"${PIVOT_DEFAULT_MODEL_FILE}\"")
target_link_libraries(pivot_inference
  PUBLIC pivot_logs
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
pivot_target_defaults(pivot_inference)

add_subdirectory(dds)  # pivot_serve: the precondition server and client over Fast DDS (issue 8)
