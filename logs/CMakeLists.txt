# pivot_logs: the MCAP writer and reader (no protobuf), and pivot_schemas: the protobuf messages
# logged on the Foxglove well-known schemas and pivot's own, with the recorder that writes them.
set(PIVOT_LOGS_SOURCES
  src/crc32.cpp
  src/compression.cpp
  src/mcap_codec.cpp
  src/mcap_chunk.cpp
  src/mcap_writer.cpp
  src/mcap_stream_reader.cpp
  src/mcap_reader.cpp
  src/mcap_tools.cpp
  src/mcap_merge.cpp
  src/data_dir.cpp
  src/sha256.cpp
)
add_library(pivot_logs ${PIVOT_LOGS_SOURCES})
add_library(pivot::logs ALIAS pivot_logs)  # as the installed package names it (docs/install.md)
set_target_properties(pivot_logs PROPERTIES EXPORT_NAME logs)
target_include_directories(pivot_logs PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(pivot_logs PRIVATE PkgConfig::ZSTD PkgConfig::LZ4)
pivot_target_defaults(pivot_logs)

# The same sources under AddressSanitizer and UBSan, for the malformed-input and round-trip tests.
if(PIVOT_BUILD_TESTS)
  add_library(pivot_logs_asan STATIC ${PIVOT_LOGS_SOURCES})
  target_include_directories(pivot_logs_asan PUBLIC include)
  target_link_libraries(pivot_logs_asan PRIVATE PkgConfig::ZSTD PkgConfig::LZ4)
  target_compile_options(pivot_logs_asan PUBLIC -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(pivot_logs_asan PUBLIC -fsanitize=address,undefined)
  pivot_target_defaults(pivot_logs_asan)
endif()

# Protobuf schemas: generated at build time; the descriptor of each travels in the logs.
add_subdirectory(proto)
add_library(pivot_schemas src/recorder.cpp src/proto_json.cpp src/log_diff.cpp)
add_library(pivot::schemas ALIAS pivot_schemas)
set_target_properties(pivot_schemas PROPERTIES EXPORT_NAME schemas)
target_include_directories(pivot_schemas PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(pivot_schemas PUBLIC pivot_logs pivot_proto)
pivot_target_defaults(pivot_schemas)
