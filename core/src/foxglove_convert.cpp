#include "pivot/foxglove_convert.hpp"

#include <google/protobuf/timestamp.pb.h>

#include "foxglove/Pose.pb.h"
#include "foxglove/SceneUpdate.pb.h"

namespace pivot {

void set_timestamp(google::protobuf::Timestamp* t, std::uint64_t ns) {
  t->set_seconds(static_cast<std::int64_t>(ns / 1000000000ull));
  t->set_nanos(static_cast<std::int32_t>(ns % 1000000000ull));
}

void set_pose(foxglove::Pose* p, const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  p->mutable_position()->set_x(X.translation().x());
  p->mutable_position()->set_y(X.translation().y());
  p->mutable_position()->set_z(X.translation().z());
  p->mutable_orientation()->set_x(q.x());
  p->mutable_orientation()->set_y(q.y());
  p->mutable_orientation()->set_z(q.z());
  p->mutable_orientation()->set_w(q.w());
}

void set_colour(foxglove::Color* c, double r, double g, double b, double a) {
  c->set_r(r), c->set_g(g), c->set_b(b), c->set_a(a);
}

foxglove::SceneEntity* add_entity(foxglove::SceneUpdate& u, const std::string& id,
                                  std::uint64_t t) {
  auto* e = u.add_entities();
  set_timestamp(e->mutable_timestamp(), t);
  e->set_frame_id("world");
  e->set_id(id);
  return e;
}

void add_primitive(foxglove::SceneEntity* e, const ObjectPrimitive& o, const Eigen::Isometry3d& X,
                   double r, double g, double b, double a) {
  const Eigen::Vector3d& d = o.dimensions;
  if (o.type == PrimitiveType::kCuboid) {
    auto* c = e->add_cubes();
    set_pose(c->mutable_pose(), X);
    c->mutable_size()->set_x(d.x()), c->mutable_size()->set_y(d.y()),
        c->mutable_size()->set_z(d.z());
    set_colour(c->mutable_color(), r, g, b, a);
  } else {
    auto* c = e->add_cylinders();
    set_pose(c->mutable_pose(), X);
    c->mutable_size()->set_x(d.x()), c->mutable_size()->set_y(d.y()),
        c->mutable_size()->set_z(d.z());
    c->set_bottom_scale(1), c->set_top_scale(1);
    set_colour(c->mutable_color(), r, g, b, a);
  }
}

}  // namespace pivot
