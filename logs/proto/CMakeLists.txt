# Generated C++ for the logged protobuf schemas (headers as "foxglove/PointCloud.pb.h").
file(GLOB_RECURSE PIVOT_PROTO_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
add_library(pivot_proto ${PIVOT_PROTO_FILES})
add_library(pivot::proto ALIAS pivot_proto)
protobuf_generate(TARGET pivot_proto LANGUAGE cpp PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
# Installed under include/pivot/proto (cmake/install.cmake), where the same names resolve.
target_include_directories(pivot_proto SYSTEM PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
set_target_properties(pivot_proto PROPERTIES EXPORT_NAME proto)
target_link_libraries(pivot_proto PUBLIC protobuf::libprotobuf)
