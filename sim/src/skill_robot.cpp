// The simulated SkillRobot and the scene's ground truth in perception's terms (skill_robot.hpp).
#include "pivot/sim/skill_robot.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "physics_internal.hpp"

namespace pivot::sim {
namespace {

using Eigen::Vector3d;

// A fingertip orientation that points its z axis along the approach direction.
Eigen::Matrix3d pointing_along(const Vector3d& z) {
  Vector3d x = Vector3d::UnitX() - z * z.x();
  if (x.norm() < 0.3) x = Vector3d::UnitY() - z * z.y();
  x.normalize();
  Eigen::Matrix3d R;
  R << x, z.cross(x), z;
  return R;
}

EnvironmentPlane plane(PlaneRole role, const Eigen::Isometry3d& X_WS, const Vector3d& p_S,
                       const Vector3d& n_S, const Vector3d& u_S, const Vector3d& v_S, double half_u,
                       double half_v) {
  EnvironmentPlane p;
  p.role = role;
  p.normal_W = X_WS.linear() * n_S;
  p.centre_W = X_WS * p_S;
  p.offset = p.normal_W.dot(p.centre_W);
  p.axis_u_W = X_WS.linear() * u_S;
  p.axis_v_W = X_WS.linear() * v_S;
  p.half_size = Eigen::Vector2d(half_u, half_v);
  return p;
}

}  // namespace

Status SimSkillRobot::create(const Scene& scene, const SimSkillRobotOptions& options,
                             std::unique_ptr<SimSkillRobot>& out) {
  if (scene.objects.empty()) return Status::error("skill robot: the scene has no object");
  std::unique_ptr<SimSkillRobot> robot(new SimSkillRobot());
  robot->options_ = options;
  robot->rng_.seed(options.seed);
  // The fingertip starts in front of the shelf's opening, pointing in.
  const Eigen::Isometry3d X_WS = scene.shelf.X_WS();
  Eigen::Isometry3d X_WF = Eigen::Isometry3d::Identity();
  X_WF.linear() = pointing_along(X_WS.linear().col(1));
  X_WF.translation() = X_WS * Vector3d(0, -0.08, 0.1);
  Scene world = scene;
  if (!options.with_arm) world.robot.urdf.clear();
  PIVOT_RETURN_IF_ERROR(
      build_physics_model(world, options.physics, &options.fingertip, X_WF, robot->model_));
  robot->data_ = PhysicsData(robot->model_);
  robot->object_body_ = 0;
  const auto& body = robot->model_.bodies()[0];
  robot->X_BO_ = robot->model_.geometries()[body.geometry].X_BG;
  out = std::move(robot);
  return Status::ok();
}

Status SimSkillRobot::create(PhysicsModel world, int object_body,
                             const SimSkillRobotOptions& options,
                             std::unique_ptr<SimSkillRobot>& out) {
  if (world.fingertip() >= 0)
    return Status::error("skill robot: the world has a fingertip already");
  if (object_body < 0 || object_body >= static_cast<int>(world.bodies().size()))
    return Status::error("skill robot: no body " + std::to_string(object_body) + " in the world");
  std::unique_ptr<SimSkillRobot> robot(new SimSkillRobot());
  robot->options_ = options;
  robot->rng_.seed(options.seed);
  const int geometry = world.bodies()[static_cast<std::size_t>(object_body)].geometry;
  const PhysicsData rest(world);
  Eigen::Isometry3d X_WF = Eigen::Isometry3d::Identity();
  X_WF.linear() = pointing_along(-Vector3d::UnitZ());
  X_WF.translation() =
      rest.X_WB[static_cast<std::size_t>(object_body)].translation() + Vector3d(0, 0, 0.5);
  PIVOT_RETURN_IF_ERROR(world.add_fingertip(options.fingertip, X_WF));
  robot->model_ = std::move(world);
  robot->data_ = PhysicsData(robot->model_);
  robot->object_body_ = object_body;
  robot->X_BO_ = robot->model_.geometries()[static_cast<std::size_t>(geometry)].X_BG;
  out = std::move(robot);
  return Status::ok();
}

void SimSkillRobot::set_observed_frame(const Eigen::Isometry3d& X_WO_perceived) {
  X_BO_ = data_.X_WB[object_body_].inverse() * X_WO_perceived;
}

double SimSkillRobot::control_period() const { return model_.options().control_dt; }

double SimSkillRobot::hand_radius() const {
  const FingertipSpec& f = model_.fingertip_spec();
  return f.shape == ShapeType::kSphere ? f.radius : 0.5 * f.box_size.z();
}

double SimSkillRobot::hand_patch_half_size() const {
  const FingertipSpec& f = model_.fingertip_spec();
  return f.shape == ShapeType::kSphere ? 0.0 : 0.5 * std::min(f.box_size.x(), f.box_size.y());
}

Status SimSkillRobot::place_hand(const Vector3d& p_WH, const Vector3d& approach_W) {
  if (!p_WH.allFinite() || !approach_W.allFinite() || std::abs(approach_W.norm() - 1) > 1e-6)
    return Status::error("place_hand: non-finite position or non-unit approach direction");
  const int f = model_.fingertip();
  Eigen::Isometry3d X_WF = Eigen::Isometry3d::Identity();
  X_WF.linear() = pointing_along(approach_W);
  X_WF.translation() = p_WH;
  if (const RobotModel* arm = model_.arm(); arm != nullptr) {
    Eigen::VectorXd q;
    const IkResult r = solve_ik(*arm, data_.robot, X_WF, data_.q, q);
    if (!r.converged) return Status::error("the arm's inverse kinematics found no solution");
    data_.q = q;
    data_.arm_tracking = true;
  }
  // Moving the hand out of contact: no motion, no warm starts left from where it was.
  data_.X_WB[f] = X_WF;
  data_.V_WB[f].setZero();
  data_.X_WRef = X_WF;
  data_.previous.clear();
  data_.contacts.clear();
  return set_command(model_, data_, HfvcCommand::velocity(Vector3d::Zero()));
}

Status SimSkillRobot::command(const HfvcCommand& command) {
  return set_command(model_, data_, command);
}

Status SimSkillRobot::step() { return sim::step(model_, data_); }

Eigen::Isometry3d SimSkillRobot::true_X_WO() const { return data_.X_WB[object_body_] * X_BO_; }

Status SimSkillRobot::observe(HandObservation& out) {
  out.time = data_.time;
  out.X_WO = true_X_WO();
  if (options_.position_noise > 0 || options_.rotation_noise > 0) {
    std::normal_distribution<double> n(0.0, 1.0);
    const Vector3d dp(n(rng_), n(rng_), n(rng_));
    const Vector3d dr(n(rng_), n(rng_), n(rng_));
    out.X_WO.translation() += options_.position_noise * dp;
    out.X_WO.linear() = internal::rotation_exp(options_.rotation_noise * dr) * out.X_WO.linear();
  }
  out.p_WH = data_.X_WB[model_.fingertip()].translation();
  out.wrench_W = data_.external_wrench_fingertip_W;
  return Status::ok();
}

std::vector<EnvironmentPlane> shelf_planes(const Shelf& s) {
  const Eigen::Isometry3d X_WS = s.X_WS();
  const double L = s.inner_length, D = s.depth, H = s.height, w = s.wall_thickness;
  const Vector3d x = Vector3d::UnitX(), y = Vector3d::UnitY(), z = Vector3d::UnitZ();
  std::vector<EnvironmentPlane> out;
  out.push_back(plane(PlaneRole::kFloor, X_WS, {0, D / 2, 0}, z, x, y, L / 2, D / 2));
  out.push_back(plane(PlaneRole::kLeftWall, X_WS, {-L / 2, D / 2, H / 2}, x, y, z, D / 2, H / 2));
  if (s.variant != ShelfVariant::kCorner)
    out.push_back(
        plane(PlaneRole::kRightWall, X_WS, {L / 2, D / 2, H / 2}, -x, y, z, D / 2, H / 2));
  if (s.variant != ShelfVariant::kNoBackWall)
    out.push_back(plane(PlaneRole::kBackWall, X_WS, {0, D, H / 2}, -y, x, z, L / 2, H / 2));
  if (s.variant == ShelfVariant::kMiddleWall) {
    out.push_back(
        plane(PlaneRole::kMiddleWall, X_WS, {-w / 2, D / 2, H / 2}, -x, y, z, D / 2, H / 2));
    out.push_back(
        plane(PlaneRole::kMiddleWall, X_WS, {w / 2, D / 2, H / 2}, x, y, z, D / 2, H / 2));
  }
  return out;
}

}  // namespace pivot::sim
