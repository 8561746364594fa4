# pivot_serve: the precondition server and its client over Fast DDS (docs/serve.md). The wire types
# are generated from idl/precondition.idl by fastddsgen at build time; Fast DDS headers stay inside
# the .cpp files of this folder, behind the plain C++ headers in include/pivot/dds/.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(PIVOT_DDS_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(PIVOT_DDS_IDL ${CMAKE_CURRENT_SOURCE_DIR}/idl/precondition.idl)
set(PIVOT_DDS_GEN_SOURCES
  ${PIVOT_DDS_GEN_DIR}/precondition.cxx
  ${PIVOT_DDS_GEN_DIR}/preconditionPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${PIVOT_DDS_GEN_SOURCES} ${PIVOT_DDS_GEN_DIR}/precondition.h ${PIVOT_DDS_GEN_DIR}/preconditionPubSubTypes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PIVOT_DDS_GEN_DIR}
  COMMAND ${FASTDDSGEN} -replace -d ${PIVOT_DDS_GEN_DIR} ${PIVOT_DDS_IDL}
  DEPENDS ${PIVOT_DDS_IDL}
  COMMENT "fastddsgen precondition.idl"
  VERBATIM)

# Generated code: compiled without our warning flags (it is not ours), its headers SYSTEM.
add_library(pivot_dds_types STATIC ${PIVOT_DDS_GEN_SOURCES})
target_include_directories(pivot_dds_types SYSTEM PUBLIC $<BUILD_INTERFACE:${PIVOT_DDS_GEN_DIR}>)
set_target_properties(pivot_dds_types PROPERTIES EXPORT_NAME dds_types)
target_link_libraries(pivot_dds_types PUBLIC fastcdr fastrtps)
set_target_properties(pivot_dds_types PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(pivot_serve STATIC
  src/transport.cpp
  src/server.cpp
  src/batcher.cpp
  src/client.cpp
  src/scene_io.cpp)
add_library(pivot::dds ALIAS pivot_serve)
set_target_properties(pivot_serve PROPERTIES EXPORT_NAME dds)
target_include_directories(pivot_serve PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE src)
target_link_libraries(pivot_serve
  PUBLIC pivot_inference
  PRIVATE pivot_dds_types nlohmann_json::nlohmann_json Threads::Threads)
pivot_target_defaults(pivot_serve)
