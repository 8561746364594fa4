// The Panda as pick-and-place sees it: kinematics to the hand's TCP and FCL collision objects of
// its URDF shapes, the shelf's boards and the object (pick_place_arm.cpp).
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "pivot/perception.hpp"
#include "pivot/sim/robot.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::sim::internal {

struct FclObject;  // an fcl::CollisionObjectd, kept out of the header

// The arm (base to panda_hand_tcp), its workspace, and what it may hit. Movable, not copyable.
struct ArmWorld {
  ArmWorld();
  ~ArmWorld();
  ArmWorld(ArmWorld&&) noexcept;
  ArmWorld& operator=(ArmWorld&&) noexcept;
  ArmWorld(const ArmWorld&) = delete;
  ArmWorld& operator=(const ArmWorld&) = delete;

  RobotModel model;
  RobotData data;
  Eigen::VectorXd q_ready;
  int hand_link = -1;
  struct LinkShape {
    int link = -1;
    bool hand = false;     // on the hand link
    bool fingers = false;  // the closed-finger block (stands for fingers that are open in reality)
    Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();
    std::unique_ptr<FclObject> object;
  };
  std::vector<LinkShape> shapes;
  std::vector<std::unique_ptr<FclObject>> shelf;  // the boards, grown by the clearance
  std::unique_ptr<FclObject> object;              // the object, or null
};

// Errors: no robot in the scene, a URDF that does not load.
Status make_arm_world(const Scene& scene, const ObjectPrimitive* object, double shelf_clearance,
                      ArmWorld& out);

// IK of the TCP to X_WG from `seed` with at most `restarts` random restarts; q gets the answer.
bool reach(ArmWorld& world, const Eigen::Isometry3d& X_WG, const Eigen::VectorXd& seed,
           int restarts, Eigen::VectorXd& q);

// What the arm at q hits: "" when nothing, else "<link> hits <board or object>". The finger block
// is never checked; the hand is checked against the object only when `hand_with_object`.
std::string arm_collision(ArmWorld& world, const Eigen::VectorXd& q, bool with_object,
                          bool hand_with_object);

// Moves the object's collision geometry (the primitive's frame O) to X_WO.
void set_object_pose(ArmWorld& world, const Eigen::Isometry3d& X_WO);

}  // namespace pivot::sim::internal
