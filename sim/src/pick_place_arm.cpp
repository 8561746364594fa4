// The Panda for pick-and-place: IK to the TCP and FCL collision checks of its URDF shapes against
// the shelf's boards and the object; and the reachability predicate built on them.
#include "pick_place_arm.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <random>

#include "pivot/sim/data_dir.hpp"
#include "pivot/sim/pick_place.hpp"

namespace pivot::sim {
namespace internal {

struct FclObject {
  explicit FclObject(std::shared_ptr<fcl::CollisionGeometryd> geometry,
                     const Eigen::Isometry3d& X = Eigen::Isometry3d::Identity())
      : object(std::move(geometry), X) {
    object.computeAABB();
  }
  void set(const Eigen::Isometry3d& X) {
    object.setTransform(X);
    object.computeAABB();
  }
  fcl::CollisionObjectd object;
  std::string name;
};

namespace {

bool collide(const FclObject& a, const FclObject& b) {
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  return fcl::collide(&a.object, &b.object, request, result) > 0;
}

std::shared_ptr<fcl::CollisionGeometryd> link_geometry(const CollisionShape& s,
                                                       Eigen::Isometry3d& X_LS) {
  switch (s.kind) {
    case ShapeKind::kBox:
      return std::make_shared<fcl::Boxd>(s.box_size.x(), s.box_size.y(), s.box_size.z());
    case ShapeKind::kSphere:
      return std::make_shared<fcl::Sphered>(s.radius);
    case ShapeKind::kCapsule:
      return std::make_shared<fcl::Capsuled>(s.radius, s.length);
    case ShapeKind::kMesh: {
      // A mesh by its bounding box (conservative); the Panda of sim/data has none.
      Eigen::Vector3d lo, hi;
      mesh_bounds(s.mesh, lo, hi);
      X_LS = X_LS * Eigen::Translation3d((lo + hi) / 2);
      const Eigen::Vector3d size = (hi - lo).cwiseMax(1e-6);
      return std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z());
    }
  }
  return nullptr;
}

}  // namespace

ArmWorld::ArmWorld() = default;
ArmWorld::~ArmWorld() = default;
ArmWorld::ArmWorld(ArmWorld&&) noexcept = default;
ArmWorld& ArmWorld::operator=(ArmWorld&&) noexcept = default;

Status make_arm_world(const Scene& scene, const ObjectPrimitive* object, double shelf_clearance,
                      ArmWorld& out) {
  out = ArmWorld();
  if (scene.robot.urdf.empty()) return Status::error("pick-place: the scene has no robot");
  const std::string path = robot_urdf_path(scene.robot.urdf);
  PIVOT_RETURN_IF_ERROR(load_robot_model(path, "panda_link0", "panda_hand_tcp", out.model)
                            .with_context("pick-place: robot.urdf"));
  out.data = RobotData(out.model);
  out.data.X_WBase = scene.robot.X_WBase;
  out.q_ready = Eigen::VectorXd::Zero(out.model.nq);
  for (int k = 0; k < out.model.nq && k < static_cast<int>(scene.robot.q.size()); ++k)
    out.q_ready[k] = scene.robot.q[k];
  out.hand_link = out.model.link_index("panda_hand");
  // The TCP in the hand link's frame, to tell the finger block (within 4 cm of it) from the palm.
  forward_kinematics(out.model, out.data, out.q_ready);
  const int tcp = out.model.tip_link;
  for (int l = 0; l < static_cast<int>(out.model.links.size()); ++l) {
    for (const CollisionShape& s : out.model.links[l].collisions) {
      ArmWorld::LinkShape shape;
      shape.link = l;
      shape.hand = l == out.hand_link;
      shape.X_LS = s.X_LS;
      auto geometry = link_geometry(s, shape.X_LS);
      if (shape.hand) {
        const Eigen::Vector3d p_W = out.data.X_WL[l] * shape.X_LS.translation();
        shape.fingers = (p_W - out.data.X_WL[tcp].translation()).norm() < 0.04;
      }
      shape.object = std::make_unique<FclObject>(std::move(geometry));
      shape.object->name = out.model.links[l].name;
      out.shapes.push_back(std::move(shape));
    }
  }
  for (const Body& b : shelf_bodies(scene.shelf)) {
    Eigen::Vector3d lo, hi;
    mesh_bounds(b.mesh, lo, hi);
    const Eigen::Vector3d size = hi - lo + Eigen::Vector3d::Constant(2 * shelf_clearance);
    auto board =
        std::make_unique<FclObject>(std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z()),
                                    b.X_WB * Eigen::Translation3d((lo + hi) / 2));
    board->name = b.name;
    out.shelf.push_back(std::move(board));
  }
  if (object) {
    const Eigen::Vector3d& d = object->dimensions;
    std::shared_ptr<fcl::CollisionGeometryd> geometry;
    if (object->type == PrimitiveType::kCuboid) {
      geometry = std::make_shared<fcl::Boxd>(d.x(), d.y(), d.z());
    } else {
      geometry = std::make_shared<fcl::Cylinderd>(d.x() / 2, d.z());
    }
    out.object = std::make_unique<FclObject>(std::move(geometry), object->X_WO);
    out.object->name = "the object";
  }
  return Status::ok();
}

bool reach(ArmWorld& world, const Eigen::Isometry3d& X_WG, const Eigen::VectorXd& seed,
           int restarts, Eigen::VectorXd& q) {
  IkOptions ik;
  ik.max_restarts = restarts;
  return solve_ik(world.model, world.data, X_WG, seed, q, ik).converged;
}

std::string arm_collision(ArmWorld& world, const Eigen::VectorXd& q, bool with_object,
                          bool hand_with_object) {
  forward_kinematics(world.model, world.data, q);
  for (ArmWorld::LinkShape& s : world.shapes) {
    if (s.fingers) continue;
    s.object->set(world.data.X_WL[s.link] * s.X_LS);
    for (const auto& board : world.shelf)
      if (collide(*s.object, *board)) return s.object->name + " hits " + board->name;
    if (world.object && with_object && (!s.hand || hand_with_object) &&
        collide(*s.object, *world.object))
      return s.object->name + " hits the object";
  }
  return "";
}

void set_object_pose(ArmWorld& world, const Eigen::Isometry3d& X_WO) {
  if (world.object) world.object->set(X_WO);
}

}  // namespace internal

std::function<bool(const Eigen::Isometry3d& X_WG)> pick_place_reachability(
    const Scene& scene, const ObjectPrimitive& perceived, int arm_configurations) {
  auto world = std::make_shared<internal::ArmWorld>();
  if (arm_configurations < 1 || !internal::make_arm_world(scene, &perceived, 0.005, *world).is_ok())
    return [](const Eigen::Isometry3d&) { return false; };
  const double approach = PickPlaceOptions{}.approach_distance;
  return [world, approach, arm_configurations](const Eigen::Isometry3d& X_WG) {
    if (!X_WG.matrix().allFinite()) return false;
    const Eigen::Isometry3d X_WPre = X_WG * Eigen::Translation3d(0, 0, -approach);
    // The IK solution from the ready pose, then from the same seeded in-limit configurations every
    // call (so the answer for a pose does not depend on what was asked before): the arm is
    // redundant, and an elbow that hits a wall in one solution may clear it in another.
    std::mt19937 rng(1);
    Eigen::VectorXd seed = world->q_ready, q_grasp, q_pre;
    for (int attempt = 0; attempt < arm_configurations; ++attempt) {
      for (int j = 0; attempt > 0 && j < world->model.nq; ++j)
        seed[j] = std::uniform_real_distribution<double>(world->model.q_lower[j],
                                                         world->model.q_upper[j])(rng);
      if (!internal::reach(*world, X_WG, seed, attempt == 0 ? 3 : 0, q_grasp)) continue;
      if (!internal::arm_collision(*world, q_grasp, true, false).empty()) continue;
      if (!internal::reach(*world, X_WPre, q_grasp, 1, q_pre)) continue;
      if (internal::arm_collision(*world, q_pre, true, false).empty()) return true;
    }
    return false;
  };
}

}  // namespace pivot::sim
