# pivot_core: perception (and, as they land, skills, the planner and the pipeline). Eigen only;
# uses logs/ for Status.
add_library(pivot_core
  src/perception.cpp
  src/perception_fit.cpp
  src/perception_log.cpp
  src/foxglove_convert.cpp
  src/tsdf.cpp
  src/point_cloud_io.cpp
  src/skill_parameters.cpp
  src/ipopt_qp.cpp
  src/hfvc_generic.cpp
  src/hfvc_shelf.cpp
  src/hfvc_execution.cpp
)
target_include_directories(pivot_core PUBLIC include PRIVATE src)
target_link_libraries(pivot_core PUBLIC pivot_logs Eigen3::Eigen PRIVATE pivot_schemas PkgConfig::IPOPT)
pivot_target_defaults(pivot_core)
