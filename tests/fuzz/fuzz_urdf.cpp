// URDF: the loader (XML depth, urdfdom, the chain, shapes) and, for a model it accepts, forward
// kinematics at zero.
#include <cstddef>
#include <cstdint>
#include <string>

#include "pivot/sim/robot.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  pivot::sim::RobotModel model;
  if (!pivot::sim::load_robot_model_from_string(xml, "panda_link0", "panda_fingertip", model,
                                                "/nonexistent")
           .is_ok())
    return 0;
  pivot::sim::RobotData robot(model);
  pivot::sim::forward_kinematics(model, robot, Eigen::VectorXd::Zero(model.nq));
  return 0;
}
