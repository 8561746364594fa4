#include "pivot/sim/capture.hpp"

#include <cmath>
#include <random>

#include "pivot/sim/data_dir.hpp"
#include "pivot/sim/render.hpp"
#include "pivot/sim/robot.hpp"

namespace pivot::sim {

Status robot_bodies(const SceneRobot& robot, std::vector<Body>& out) {
  out.clear();
  if (robot.urdf.empty()) return Status::ok();
  const std::string path = robot_urdf_path(robot.urdf);
  RobotModel model;
  PIVOT_RETURN_IF_ERROR(
      load_robot_model(path, "panda_link0", "panda_fingertip", model).with_context("robot.urdf"));
  if (static_cast<int>(robot.q.size()) != model.nq) {
    return Status::error("robot.q has " + std::to_string(robot.q.size()) +
                         " values, the robot has " + std::to_string(model.nq) + " joints");
  }
  RobotData data(model);
  data.X_WBase = robot.X_WBase;
  forward_kinematics(model, data, Eigen::Map<const Eigen::VectorXd>(robot.q.data(), model.nq));
  out = collision_bodies(model, data);
  return Status::ok();
}

ObjectPrimitive true_primitive(const SceneObject& o) {
  ObjectPrimitive t;
  t.type = o.shape == ObjectShape::kCylinder ? PrimitiveType::kCylinder : PrimitiveType::kCuboid;
  t.dimensions = o.dimensions;
  t.X_WO = o.X_WO;
  t.confidence = 1;
  if (o.shape == ObjectShape::kMesh) {
    Body b;
    if (object_body(o, b).is_ok()) {
      Eigen::Vector3d lo, hi;
      mesh_bounds(b.mesh, lo, hi);
      t.dimensions = hi - lo;
      t.X_WO = o.X_WO * Eigen::Translation3d((hi + lo) / 2);
    }
  }
  return t;
}

std::array<float, 4> label_colour(Label label) {
  switch (label) {
    case Label::kObject:
      return {0.95f, 0.25f, 0.15f, 1.0f};
    case Label::kShelfBottom:
      return {0.25f, 0.55f, 0.95f, 1.0f};
    case Label::kShelfWall:
      return {0.35f, 0.85f, 0.45f, 1.0f};
    case Label::kRobot:
      return {0.85f, 0.85f, 0.85f, 1.0f};
    case Label::kBackground:
      break;
  }
  return {0.5f, 0.5f, 0.5f, 1.0f};
}

namespace {

// Static shelf, dynamic objects and robot links, in one Embree scene.
Status build_depth_scene(const std::vector<Body>& bodies, const CaptureOptions& options,
                         DepthScene& ds) {
  DepthSceneOptions o;
  o.threads = options.threads;
  o.embree_config = options.embree_config;
  PIVOT_RETURN_IF_ERROR(ds.init(o));
  for (const Body& b : bodies) {
    const bool fixed = b.label == Label::kShelfBottom || b.label == Label::kShelfWall;
    PIVOT_RETURN_IF_ERROR(fixed ? ds.add_static(b) : ds.add_dynamic(b));
  }
  return ds.commit();
}

// The shelf's outer box (with a margin) in world, for cropping the fused cloud.
void shelf_crop_box(const Shelf& s, double margin, Eigen::Isometry3d& X_WBox,
                    Eigen::Vector3d& size) {
  const double outer_depth = s.depth + s.wall_thickness;
  size = Eigen::Vector3d(s.inner_length + 2 * s.wall_thickness, outer_depth,
                         s.height + s.bottom_thickness) +
         Eigen::Vector3d::Constant(2 * margin);
  X_WBox = s.X_WS() * Eigen::Translation3d(0, outer_depth / 2, (s.height - s.bottom_thickness) / 2);
}

// Unit vector drawn uniformly on the sphere (horizontal: on the circle z = 0).
Eigen::Vector3d random_direction(std::mt19937_64& g, bool horizontal) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (;;) {
    Eigen::Vector3d d(n(g), n(g), horizontal ? 0.0 : n(g));
    if (d.norm() > 1e-6) return d.normalized();
  }
}

// SensorStress::flying_pixels on one rendered image: an edge pixel's depth moved toward its
// neighbour's. Edges are found on the noise-free depth (DepthImage::depth_exact), like the camera
// model's own edge dropout.
void add_flying_pixels(double share, double edge_threshold, std::mt19937_64& g, DepthImage& im) {
  if (share <= 0 || im.depth_exact.size() != im.depth.size()) return;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::vector<float> z = im.depth;  // the neighbours' depths before any pixel moves
  for (int v = 0; v < im.height; ++v)
    for (int x = 0; x < im.width; ++x) {
      const std::size_t i = im.index(x, v);
      if (z[i] <= 0 || im.depth_exact[i] <= 0) continue;
      // The neighbour across the largest jump, if it is an edge.
      float best = 0, other = 0;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int a = x + du[k], b = v + dv[k];
        if (a < 0 || b < 0 || a >= im.width || b >= im.height) continue;
        const std::size_t j = im.index(a, b);
        if (z[j] <= 0 || im.depth_exact[j] <= 0) continue;
        const float jump = std::abs(im.depth_exact[j] - im.depth_exact[i]);
        if (jump > edge_threshold && jump > best) best = jump, other = z[j];
      }
      if (best == 0) continue;
      const double draw = u(g), t = u(g);
      if (draw < share) im.depth[i] = static_cast<float>(z[i] + t * (other - z[i]));
    }
}

}  // namespace

Status SensorStress::check() const {
  const std::pair<const char*, double> fields[] = {
      {"axial_sigma_at_half_metre", axial_sigma_at_half_metre},
      {"flying_pixels", flying_pixels},
      {"extrinsic_position", extrinsic_position},
      {"extrinsic_rotation", extrinsic_rotation},
      {"tilt", tilt}};
  for (const auto& [name, v] : fields)
    if (!std::isfinite(v) || v < 0)
      return Status::error(std::string("stress.") + name + " must be finite and non-negative");
  if (flying_pixels > 1) return Status::error("stress.flying_pixels must be at most 1");
  if (axial_sigma_at_half_metre > 0.05 || extrinsic_position > 0.1)
    return Status::error("stress: a depth noise or calibration error above 5 / 10 cm is no rig");
  if (extrinsic_rotation > 0.5 || tilt > 0.5)
    return Status::error("stress: an extrinsic error or tilt above 0.5 rad is no rig");
  return Status::ok();
}

Status capture_scene(const Scene& scene, const CaptureOptions& options, SceneCapture& out) {
  out = SceneCapture{};
  if (options.validate) PIVOT_RETURN_IF_ERROR(validate_scene(scene));
  out.bodies = shelf_bodies(scene.shelf);
  for (const SceneObject& o : scene.objects) {
    Body b;
    PIVOT_RETURN_IF_ERROR(object_body(o, b));
    out.bodies.push_back(std::move(b));
  }
  std::vector<Body> links;
  PIVOT_RETURN_IF_ERROR(robot_bodies(scene.robot, links));
  out.bodies.insert(out.bodies.end(), links.begin(), links.end());

  const SensorStress& stress = options.stress;
  PIVOT_RETURN_IF_ERROR(stress.check());
  DepthScene ds;
  PIVOT_RETURN_IF_ERROR(build_depth_scene(out.bodies, options, ds));
  DepthNoise noise = scene.depth_noise ? DepthNoise{} : DepthNoise::off();
  if (stress.axial_sigma_at_half_metre > 0 && noise.enabled) {
    const double scale =
        stress.axial_sigma_at_half_metre / (noise.axial_a + noise.axial_b * 0.5 * 0.5);
    noise.axial_a *= scale;
    noise.axial_b *= scale;
  }
  std::vector<PointCloud> clouds(scene.cameras.size());
  for (std::size_t i = 0; i < scene.cameras.size(); ++i) {
    // One stream per camera, so adding a camera does not change the others' noise.
    std::mt19937 rng(static_cast<std::uint32_t>(scene.seed * 1000003u + i));
    out.depth.emplace_back();
    PIVOT_RETURN_IF_ERROR(render_depth(ds, scene.cameras[i], noise, rng, out.depth.back())
                              .with_context("camera " + scene.cameras[i].name));
    // The stress streams are separate from the camera's, so a stress variant leaves the rest of
    // the frame as it was.
    std::mt19937_64 stress_rng(scene.seed * 7919u + 104729u * (i + 1));
    add_flying_pixels(stress.flying_pixels, noise.edge_threshold, stress_rng, out.depth.back());
    Camera believed = scene.cameras[i];
    if (stress.extrinsic_position > 0 || stress.extrinsic_rotation > 0) {
      const Eigen::Vector3d dp = random_direction(stress_rng, false) * stress.extrinsic_position;
      const Eigen::AngleAxisd dr(stress.extrinsic_rotation, random_direction(stress_rng, false));
      believed.X_WCam = Eigen::Translation3d(dp) * believed.X_WCam * dr;
    }
    out.believed_X_WCam.push_back(believed.X_WCam);
    CloudStats st;
    PIVOT_RETURN_IF_ERROR(
        deproject_to_world(out.depth.back(), believed, clouds[i], static_cast<int>(i), &st));
    out.deprojection.points_in += st.points_in, out.deprojection.points_out += st.points_out;
    out.deprojection.non_finite += st.non_finite;
  }
  PointCloud fused, cropped;
  PIVOT_RETURN_IF_ERROR(fuse(clouds, fused));
  Eigen::Isometry3d X_WBox;
  Eigen::Vector3d size;
  shelf_crop_box(scene.shelf, options.crop_margin, X_WBox, size);
  PIVOT_RETURN_IF_ERROR(crop_box(fused, X_WBox, size, cropped, &out.cropping));
  if (options.voxel_size > 0)
    PIVOT_RETURN_IF_ERROR(
        voxel_downsample(cropped, options.voxel_size, out.fused, &out.downsampling));
  else
    out.fused = std::move(cropped);
  if (stress.tilt > 0) {
    std::mt19937_64 tilt_rng(scene.seed * 15485863u + 1);
    out.X_WtiltW =
        Eigen::Isometry3d(Eigen::AngleAxisd(stress.tilt, random_direction(tilt_rng, true)));
    const Eigen::Matrix3f R = out.X_WtiltW.linear().cast<float>();
    for (Eigen::Vector3f& p : out.fused.positions) p = R * p;
    for (Eigen::Isometry3d& X : out.believed_X_WCam) X = out.X_WtiltW * X;
  }
  return Status::ok();
}

Status render_debug_images(const Scene& scene, const SceneCapture& capture,
                           std::vector<RgbaImage>& out, const MarkerList* extra) {
  out.clear();
  if (scene.cameras.empty()) return Status::ok();
  const CameraIntrinsics& k0 = scene.cameras.front().intrinsics;
  Status st;
  std::unique_ptr<Renderer> renderer = Renderer::create(k0.width, k0.height, st);
  PIVOT_RETURN_IF_ERROR(st);
  MarkerList markers = extra ? *extra : MarkerList();  // the caller's markers, then ours
  std::vector<Rgba> colours;
  for (Label l : capture.fused.labels) colours.push_back(label_colour(l));
  markers.add_points(capture.fused.positions, colours, 1.0f);
  for (const SceneObject& o : scene.objects) markers.add_pose(o.X_WO, 0.05);
  PIVOT_RETURN_IF_ERROR(markers.status());
  // One renderer serves every camera: it resizes its framebuffer to each camera's image.
  for (const Camera& cam : scene.cameras) {
    out.emplace_back();
    PIVOT_RETURN_IF_ERROR(renderer->render(cam, capture.bodies, markers, out.back())
                              .with_context("debug image " + cam.name));
  }
  return Status::ok();
}

}  // namespace pivot::sim
