# pivot_sim: scenes, the robot model (urdfdom), Embree depth cameras and clouds, the OSMesa debug
# renderer, and the scene capture that logs it all.

add_library(pivot_sim
  src/shapes.cpp
  src/camera_model.cpp
  src/scene.cpp
  src/scene_file.cpp
  src/robot.cpp
  src/depth_camera.cpp
  src/point_cloud.cpp
  src/png.cpp
  src/plot.cpp
  src/plot_font.cpp
  src/gl_context_osmesa.cpp
  src/render.cpp
  src/capture.cpp
  src/scene_log.cpp
  src/contact_geometry.cpp
  src/physics_model.cpp
  src/physics_solver.cpp
  src/physics_step.cpp
  src/physics_subspace.cpp
  src/physics_log.cpp
  src/skill_robot.cpp
  src/skill_log.cpp
  src/estimated_scorer.cpp
  src/pick_place.cpp
  src/pick_place_arm.cpp
  src/datagen.cpp
  src/datagen_shards.cpp
  src/datagen_stats.cpp
  src/observation.cpp
  src/task_sample.cpp
  src/task_run.cpp
  src/data_dir.cpp
)
add_library(pivot::sim ALIAS pivot_sim)
set_target_properties(pivot_sim PROPERTIES EXPORT_NAME sim)
target_include_directories(pivot_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(pivot_sim
  PUBLIC pivot_core pivot_logs Eigen3::Eigen
  PRIVATE pivot_schemas embree urdfdom::urdfdom_model PNG::PNG PkgConfig::OSMESA fcl nlohmann_json::nlohmann_json Threads::Threads)
# The Panda's URDF folder in the source tree: where a build tree's programs find it; installed
# programs find share/pivot/sim (src/data_dir.cpp, docs/install.md).
set_source_files_properties(src/data_dir.cpp PROPERTIES
  COMPILE_DEFINITIONS "PIVOT_SIM_SOURCE_DATA_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/data\"")
pivot_target_defaults(pivot_sim)
