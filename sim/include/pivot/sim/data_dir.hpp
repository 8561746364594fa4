// The folder a scene's relative robot URDF name ("panda.urdf") is found in: share/pivot/sim of an
// installed pivot, sim/data of the source tree in a build tree (logs/data_dir.hpp,
// docs/install.md).
#pragma once

#include <string>

namespace pivot::sim {

// data_dir("sim", <the source tree's sim/data>): $PIVOT_DATA_DIR/sim when that variable is set.
[[nodiscard]] std::string sim_data_dir();

// A scene's robot.urdf as a file path: an absolute path as it is, a relative one under
// sim_data_dir().
[[nodiscard]] std::string robot_urdf_path(const std::string& urdf);

}  // namespace pivot::sim
