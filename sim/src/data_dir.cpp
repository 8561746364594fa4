// The robot data folder at run time (data_dir.hpp).
#include "pivot/sim/data_dir.hpp"

#include "pivot/logs/data_dir.hpp"

namespace pivot::sim {

std::string sim_data_dir() { return logs::data_dir("sim", PIVOT_SIM_SOURCE_DATA_DIR); }

std::string robot_urdf_path(const std::string& urdf) {
  if (!urdf.empty() && urdf.front() == '/') return urdf;
  return sim_data_dir() + "/" + urdf;
}

}  // namespace pivot::sim
