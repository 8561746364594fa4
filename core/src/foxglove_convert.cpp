#include "pivot/foxglove_convert.hpp"

#include <google/protobuf/timestamp.pb.h>

#include "foxglove/Pose.pb.h"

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

}  // namespace pivot
