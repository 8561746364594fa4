# pivot_core: perception, skills, the planner. Eigen in its headers; PCL (perception_reduce.cpp) and
# OpenCV (depth_filter.cpp) each inside one .cpp;
# uses logs/ for Status.
add_library(pivot_core
  src/perception.cpp
  src/perception_fit.cpp
  src/perception_reduce.cpp
  src/depth_filter.cpp
  src/perception_log.cpp
  src/foxglove_convert.cpp
  src/tsdf.cpp
  src/point_cloud_io.cpp
  src/skill_parameters.cpp
  src/parameter_encoding.cpp
  src/dense_ldlt.cpp
  src/ipopt_qp.cpp
  src/hfvc_generic.cpp
  src/hfvc_contacts.cpp
  src/hfvc_shelf.cpp
  src/hfvc_force_qp.cpp
  src/hfvc_execution.cpp
  src/pick_place.cpp
  src/planner.cpp
)
add_library(pivot::core ALIAS pivot_core)
set_target_properties(pivot_core PROPERTIES EXPORT_NAME core)
target_include_directories(pivot_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE src)
target_link_libraries(pivot_core PUBLIC pivot_logs Eigen3::Eigen
  PRIVATE pivot_schemas PkgConfig::IPOPT PkgConfig::PCL opencv_core opencv_imgproc)
pivot_target_defaults(pivot_core)

# Ipopt's CPU clock, made cheap (pivot/ipopt_clock.hpp): an object library that pivot's programs
# link, so that its definitions of Ipopt::CpuTime and Ipopt::SysTime are in the executable and
# exported for libipopt to bind to. Opt-in for programs that embed pivot.
add_library(pivot_ipopt_clock OBJECT src/ipopt_clock.cpp)
add_library(pivot::ipopt_clock ALIAS pivot_ipopt_clock)
set_target_properties(pivot_ipopt_clock PROPERTIES EXPORT_NAME ipopt_clock)
target_include_directories(pivot_ipopt_clock
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(pivot_ipopt_clock PRIVATE PkgConfig::IPOPT INTERFACE ${CMAKE_DL_LIBS})
target_link_options(pivot_ipopt_clock INTERFACE
  "LINKER:--export-dynamic-symbol=_ZN5Ipopt7CpuTimeEv"
  "LINKER:--export-dynamic-symbol=_ZN5Ipopt7SysTimeEv")
pivot_target_defaults(pivot_ipopt_clock)
