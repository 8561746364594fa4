# `cmake --install BUILD --prefix P` (docs/install.md): the libraries a host program links, their
# public headers, the programs, the data they read at run time, and the CMake package that gives
# the targets pivot::logs, pivot::core, pivot::sim, pivot::inference and pivot::dds.
include(CMakePackageConfigHelpers)

set(PIVOT_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/pivot)
set(PIVOT_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/pivot)

# The libraries, with those the five link privately: static libraries carry their private links
# to whoever links them, so those must be installed and exported too (pivot::proto,
# pivot::schemas, pivot::dds_types). pivot::ipopt_clock is the opt-in cheap Ipopt clock.
install(TARGETS pivot_logs pivot_schemas pivot_core pivot_ipopt_clock pivot_sim pivot_inference
    pivot_dds_types pivot_serve
  EXPORT pivotTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  OBJECTS DESTINATION ${CMAKE_INSTALL_LIBDIR}/pivot
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# The generated protobuf headers' folder is pivot::proto's own include directory.
install(TARGETS pivot_proto
  EXPORT pivotTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pivot/proto)
# `cmake --install --strip` (and cpack, CPACK_STRIP_FILES) strips the programs; the static
# libraries then lose their debug information too, most of their size (as Debian's dh_strip does).
install(CODE "
  if(CMAKE_INSTALL_DO_STRIP)
    file(GLOB pivot_archives \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/libpivot_*.a\")
    foreach(archive IN LISTS pivot_archives)
      execute_process(COMMAND \"${CMAKE_STRIP}\" --strip-debug \"\${archive}\" COMMAND_ERROR_IS_FATAL ANY)
    endforeach()
  endif()")

# Public headers: one include/ per part, merged under include/pivot/. The generated protobuf
# headers go to include/pivot/proto (pivot::proto's include directory there), so that
# "foxglove/PointCloud.pb.h" cannot collide with another package's foxglove headers.
install(DIRECTORY
    ${PROJECT_SOURCE_DIR}/logs/include/
    ${PROJECT_SOURCE_DIR}/core/include/
    ${PROJECT_SOURCE_DIR}/sim/include/
    ${PROJECT_SOURCE_DIR}/inference/include/
    ${PROJECT_SOURCE_DIR}/inference/dds/include/
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_BINARY_DIR}/logs/proto/
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pivot/proto
  FILES_MATCHING PATTERN "*.pb.h" PATTERN "CMakeFiles" EXCLUDE)

# The programs: `pivot` and the helpers it runs from its own folder (tools/pivot/main.cpp).
install(TARGETS pivot pivot_run_cli pivot_train_cli pivot_dds
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Data read at run time from <prefix>/share/pivot (logs/data_dir.hpp): the Panda's URDF (and any
# meshes beside it), the shipped model, the logged schemas and the DDS wire types.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/sim/data/ DESTINATION ${PIVOT_INSTALL_DATADIR}/sim)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/inference/models/ DESTINATION ${PIVOT_INSTALL_DATADIR}/models)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/logs/proto/ DESTINATION ${PIVOT_INSTALL_DATADIR}/proto
  FILES_MATCHING PATTERN "*.proto")
install(FILES ${PROJECT_SOURCE_DIR}/inference/dds/idl/precondition.idl
  DESTINATION ${PIVOT_INSTALL_DATADIR}/idl)

# The CMake package: pivotConfig.cmake finds every dependency the exported targets name, then
# loads the targets; pivotConfigVersion.cmake accepts requests of the same 0.minor version.
install(EXPORT pivotTargets NAMESPACE pivot:: DESTINATION ${PIVOT_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/pivotConfig.cmake.in
  ${PROJECT_BINARY_DIR}/pivotConfig.cmake
  INSTALL_DESTINATION ${PIVOT_INSTALL_CMAKEDIR}
  PATH_VARS PIVOT_INSTALL_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pivotConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/pivotConfig.cmake ${PROJECT_BINARY_DIR}/pivotConfigVersion.cmake
  DESTINATION ${PIVOT_INSTALL_CMAKEDIR})
