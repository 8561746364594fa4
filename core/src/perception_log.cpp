#include "pivot/perception_log.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "foxglove/PointCloud.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "pivot/foxglove_convert.hpp"
#include "pivot/logs/recorder.hpp"

namespace pivot {

namespace {

foxglove::SceneUpdate object_update(const PerceptionResult& r, std::uint64_t t) {
  foxglove::SceneUpdate u;
  auto* e = add_entity(u, "estimate", t);
  const ObjectPrimitive& o = r.object;
  auto* kv = e->add_metadata();
  kv->set_key("primitive"), kv->set_value(describe(o));
  if (o.type == PrimitiveType::kCylinder) {
    auto* c = e->add_cylinders();
    set_pose(c->mutable_pose(), o.X_WO);
    c->mutable_size()->set_x(o.dimensions.x()), c->mutable_size()->set_y(o.dimensions.y());
    c->mutable_size()->set_z(o.dimensions.z());
    c->set_bottom_scale(1), c->set_top_scale(1);
    set_colour(c->mutable_color(), 1.0, 0.8, 0.1, 0.6);
  } else {
    auto* c = e->add_cubes();
    set_pose(c->mutable_pose(), o.X_WO);
    c->mutable_size()->set_x(o.dimensions.x()), c->mutable_size()->set_y(o.dimensions.y());
    c->mutable_size()->set_z(o.dimensions.z());
    set_colour(c->mutable_color(), 1.0, 0.8, 0.1, 0.6);
  }
  return u;
}

// Each plane as a 2 mm thick box over its extent, with an arrow along its normal.
foxglove::SceneUpdate planes_update(const PerceptionResult& r, std::uint64_t t) {
  foxglove::SceneUpdate u;
  for (std::size_t i = 0; i < r.planes.size(); ++i) {
    const EnvironmentPlane& p = r.planes[i];
    auto* e = add_entity(u, "plane_" + std::to_string(i), t);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear().col(0) = p.axis_u_W.normalized();
    X.linear().col(1) = p.axis_v_W.normalized();
    X.linear().col(2) = p.normal_W.normalized();
    X.translation() = p.centre_W;
    auto* c = e->add_cubes();
    set_pose(c->mutable_pose(), X);
    c->mutable_size()->set_x(2 * p.half_size.x()), c->mutable_size()->set_y(2 * p.half_size.y());
    c->mutable_size()->set_z(0.002);
    set_colour(c->mutable_color(), 0.3, 0.6, 1.0, 0.35);
    auto* a = e->add_arrows();
    Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
    A.translation() = p.centre_W;
    // Foxglove arrows point along their pose's x axis.
    A.linear() =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), p.normal_W).toRotationMatrix();
    set_pose(a->mutable_pose(), A);
    a->set_shaft_length(0.04), a->set_shaft_diameter(0.004), a->set_head_length(0.015),
        a->set_head_diameter(0.01);
    set_colour(a->mutable_color(), 0.3, 0.6, 1.0, 1.0);
  }
  return u;
}

foxglove::SceneUpdate contacts_update(const PerceptionResult& r, std::uint64_t t) {
  foxglove::SceneUpdate u;
  auto* e = add_entity(u, "contacts", t);
  for (const ContactCandidate& c : r.contacts) {
    auto* s = e->add_spheres();
    set_pose(s->mutable_pose(), Eigen::Isometry3d(Eigen::Translation3d(c.p_WC)));
    s->mutable_size()->set_x(0.004), s->mutable_size()->set_y(0.004),
        s->mutable_size()->set_z(0.004);
    if (c.in_contact)
      set_colour(s->mutable_color(), 0.9, 0.1, 0.1, 1.0);
    else
      set_colour(s->mutable_color(), 0.1, 0.1, 0.1, 1.0);
  }
  return u;
}

foxglove::PointCloud segmented(const PerceptionResult& r, std::span<const Eigen::Vector3f> points,
                               std::uint64_t t) {
  std::vector<std::uint8_t> label(points.size(), 0);
  for (int i : r.object_indices) label[static_cast<std::size_t>(i)] = 1;
  for (int i : r.environment_indices) label[static_cast<std::size_t>(i)] = 2;
  foxglove::PointCloud m;
  set_timestamp(m.mutable_timestamp(), t);
  m.set_frame_id("world");
  set_pose(m.mutable_pose(), Eigen::Isometry3d::Identity());
  m.set_point_stride(16);
  const char* names[4] = {"x", "y", "z", "segment"};
  for (int i = 0; i < 4; ++i) {
    auto* f = m.add_fields();
    f->set_name(names[i]), f->set_offset(static_cast<std::uint32_t>(4 * i));
    f->set_type(i < 3 ? foxglove::PackedElementField::FLOAT32
                      : foxglove::PackedElementField::UINT8);
  }
  std::string data(points.size() * 16, '\0');
  for (std::size_t i = 0; i < points.size(); ++i) {
    std::memcpy(&data[16 * i], points[i].data(), 12);
    data[16 * i + 12] = static_cast<char>(label[i]);
  }
  m.set_data(std::move(data));
  return m;
}

}  // namespace

logs::Status log_perception(logs::Recorder& rec, const PerceptionResult& r,
                            std::span<const Eigen::Vector3f> points, std::uint64_t t) {
  PIVOT_RETURN_IF_ERROR(rec.write("/perception/object", object_update(r, t), t));
  PIVOT_RETURN_IF_ERROR(rec.write("/perception/planes", planes_update(r, t), t));
  PIVOT_RETURN_IF_ERROR(rec.write("/perception/contacts", contacts_update(r, t), t));
  return rec.write("/perception/segmented", segmented(r, points, t), t);
}

std::string describe(const ObjectPrimitive& o) {
  // Yaw of whichever body axis lies flattest (a vertical axis has no meaningful yaw).
  const Eigen::Matrix3d R = o.X_WO.linear();
  int flat = 0;
  for (int k = 1; k < 3; ++k) flat = std::abs(R(2, k)) < std::abs(R(2, flat)) ? k : flat;
  const Eigen::Vector3d p = o.X_WO.translation(), x = R.col(flat);
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%s %.1f x %.1f x %.1f mm at (%.3f, %.3f, %.3f) m, yaw %.1f deg, confidence %.2f",
                o.type == PrimitiveType::kCylinder ? "cylinder" : "cuboid", o.dimensions.x() * 1e3,
                o.dimensions.y() * 1e3, o.dimensions.z() * 1e3, p.x(), p.y(), p.z(),
                std::atan2(x.y(), x.x()) * 180 / M_PI, o.confidence);
  return buf;
}

}  // namespace pivot
