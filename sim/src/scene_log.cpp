#include "pivot/sim/scene_log.hpp"

#include <cstring>

#include "foxglove/CameraCalibration.pb.h"
#include "foxglove/CompressedImage.pb.h"
#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/PointCloud.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "foxglove/RawImage.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "pivot/foxglove_convert.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/recorder.hpp"

namespace pivot::sim {

namespace {

void add_transform(foxglove::FrameTransforms& tfs, const std::string& parent,
                   const std::string& child, const Eigen::Isometry3d& X, std::uint64_t t) {
  auto* tf = tfs.add_transforms();
  set_timestamp(tf->mutable_timestamp(), t);
  tf->set_parent_frame_id(parent), tf->set_child_frame_id(child);
  const Eigen::Quaterniond q(X.linear());
  tf->mutable_translation()->set_x(X.translation().x());
  tf->mutable_translation()->set_y(X.translation().y());
  tf->mutable_translation()->set_z(X.translation().z());
  tf->mutable_rotation()->set_x(q.x()), tf->mutable_rotation()->set_y(q.y());
  tf->mutable_rotation()->set_z(q.z()), tf->mutable_rotation()->set_w(q.w());
}

foxglove::CameraCalibration calibration(const Camera& c, std::uint64_t t) {
  foxglove::CameraCalibration m;
  set_timestamp(m.mutable_timestamp(), t);
  m.set_frame_id("cam_" + c.name);
  m.set_width(static_cast<std::uint32_t>(c.intrinsics.width));
  m.set_height(static_cast<std::uint32_t>(c.intrinsics.height));
  m.set_distortion_model("plumb_bob");
  for (int i = 0; i < 5; ++i) m.add_d(0.0);
  // Foxglove's K and P use pixel-corner coordinates shifted by half a pixel from ours.
  const double fx = c.intrinsics.fx, fy = c.intrinsics.fy, cx = c.intrinsics.cx - 0.5,
               cy = c.intrinsics.cy - 0.5;
  for (double v : {fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0}) m.add_k(v);
  for (double v : {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}) m.add_r(v);
  for (double v : {fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0}) m.add_p(v);
  return m;
}

foxglove::RawImage depth_image(const Camera& c, const DepthImage& d, std::uint64_t t) {
  foxglove::RawImage m;
  set_timestamp(m.mutable_timestamp(), t);
  m.set_frame_id("cam_" + c.name);
  m.set_width(static_cast<std::uint32_t>(d.width)),
      m.set_height(static_cast<std::uint32_t>(d.height));
  m.set_encoding("32FC1");
  m.set_step(static_cast<std::uint32_t>(d.width * 4));
  m.set_data(
      std::string(reinterpret_cast<const char*>(d.depth.data()), d.depth.size() * sizeof(float)));
  return m;
}

foxglove::PointCloud cloud_message(const PointCloud& cloud, std::uint64_t t) {
  foxglove::PointCloud m;
  set_timestamp(m.mutable_timestamp(), t);
  m.set_frame_id("world");
  set_pose(m.mutable_pose(), Eigen::Isometry3d::Identity());
  m.set_point_stride(16);
  const std::pair<const char*, foxglove::PackedElementField::NumericType> fields[] = {
      {"x", foxglove::PackedElementField::FLOAT32},
      {"y", foxglove::PackedElementField::FLOAT32},
      {"z", foxglove::PackedElementField::FLOAT32},
      {"label", foxglove::PackedElementField::UINT8}};
  for (int i = 0; i < 4; ++i) {
    auto* f = m.add_fields();
    f->set_name(fields[i].first), f->set_offset(static_cast<std::uint32_t>(4 * i)),
        f->set_type(fields[i].second);
  }
  std::string data(cloud.size() * 16, '\0');
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    std::memcpy(&data[16 * i], cloud.positions[i].data(), 12);
    data[16 * i + 12] = static_cast<char>(cloud.labels[i]);
  }
  m.set_data(std::move(data));
  return m;
}

// Ground truth as a 3D scene: every body as its box (objects as their primitive).
foxglove::SceneUpdate truth_scene(const Scene& scene, const SceneCapture& cap, std::uint64_t t) {
  foxglove::SceneUpdate u;
  for (const Body& b : cap.bodies) {
    auto* e = u.add_entities();
    set_timestamp(e->mutable_timestamp(), t);
    e->set_frame_id("world"), e->set_id(b.name);
    Eigen::Vector3d lo, hi;
    mesh_bounds(b.mesh, lo, hi);
    const Eigen::Isometry3d X = b.X_WB * Eigen::Translation3d((lo + hi) / 2);
    const bool cylinder = b.label == Label::kObject && !scene.objects.empty() &&
                          scene.objects[0].shape == ObjectShape::kCylinder;
    auto colour = [&](foxglove::Color* c) {
      c->set_r(b.rgba[0]), c->set_g(b.rgba[1]), c->set_b(b.rgba[2]), c->set_a(b.rgba[3]);
    };
    if (cylinder) {
      auto* c = e->add_cylinders();
      set_pose(c->mutable_pose(), X);
      c->mutable_size()->set_x(hi.x() - lo.x()), c->mutable_size()->set_y(hi.y() - lo.y()),
          c->mutable_size()->set_z(hi.z() - lo.z());
      c->set_bottom_scale(1), c->set_top_scale(1);
      colour(c->mutable_color());
    } else {
      auto* c = e->add_cubes();
      set_pose(c->mutable_pose(), X);
      c->mutable_size()->set_x(hi.x() - lo.x()), c->mutable_size()->set_y(hi.y() - lo.y()),
          c->mutable_size()->set_z(hi.z() - lo.z());
      colour(c->mutable_color());
    }
  }
  return u;
}

}  // namespace

Status log_scene(logs::Recorder& rec, const Scene& scene, const SceneCapture& cap,
                 const std::vector<RgbaImage>& debug, std::uint64_t t) {
  foxglove::FrameTransforms tfs;
  add_transform(tfs, "world", "shelf", scene.shelf.X_WS(), t);
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    add_transform(tfs, "world", i ? "object_" + std::to_string(i) : "object", scene.objects[i].X_WO,
                  t);
  }
  for (const Camera& c : scene.cameras) add_transform(tfs, "world", "cam_" + c.name, c.X_WCam, t);
  PIVOT_RETURN_IF_ERROR(rec.write("/tf", tfs, t));
  for (std::size_t i = 0; i < scene.cameras.size(); ++i) {
    const Camera& c = scene.cameras[i];
    const std::string base = "/camera/" + c.name;
    PIVOT_RETURN_IF_ERROR(rec.write(base + "/calibration", calibration(c, t), t));
    if (i < cap.depth.size())
      PIVOT_RETURN_IF_ERROR(rec.write(base + "/depth", depth_image(c, cap.depth[i], t), t));
    if (i < debug.size()) {
      std::vector<std::uint8_t> png;
      PIVOT_RETURN_IF_ERROR(encode_png(debug[i], png));
      foxglove::CompressedImage img;
      set_timestamp(img.mutable_timestamp(), t);
      img.set_frame_id("cam_" + c.name), img.set_format("png");
      img.set_data(std::string(png.begin(), png.end()));
      PIVOT_RETURN_IF_ERROR(rec.write(base + "/debug", img, t));
    }
  }
  PIVOT_RETURN_IF_ERROR(rec.write("/perception/cloud", cloud_message(cap.fused, t), t));
  for (const SceneObject& o : scene.objects) {
    foxglove::PoseInFrame pose;
    set_timestamp(pose.mutable_timestamp(), t);
    pose.set_frame_id("world");
    set_pose(pose.mutable_pose(), o.X_WO);
    PIVOT_RETURN_IF_ERROR(rec.write("/truth/object", pose, t));
  }
  PIVOT_RETURN_IF_ERROR(rec.write("/truth/scene", truth_scene(scene, cap, t), t));
  const std::string json = scene_to_json(scene);
  PIVOT_RETURN_IF_ERROR(rec.attach(
      {t, t, "scene.json", "application/json", logs::Bytes(json.begin(), json.end()), 0}));
  logs::KeyValueMap meta{{"seed", std::to_string(scene.seed)},
                         {"cameras", std::to_string(scene.cameras.size())},
                         {"objects", std::to_string(scene.objects.size())}};
  if (!scene.objects.empty()) meta["object"] = scene.objects[0].name;
  return rec.metadata({"scene", meta});
}

Status scene_from_log(const std::string& path, Scene& out) {
  logs::McapReader reader;
  PIVOT_RETURN_IF_ERROR(reader.open(path));
  for (const auto& index : reader.attachment_indexes()) {
    if (index.name != "scene.json") continue;
    logs::Attachment a;
    PIVOT_RETURN_IF_ERROR(reader.read_attachment(index, a));
    return scene_from_json(std::string(a.data.begin(), a.data.end()), out)
        .with_context(path + ": scene.json");
  }
  return Status::error(path + " holds no scene.json attachment (not a scene log)");
}

}  // namespace pivot::sim
