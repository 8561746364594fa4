// Tests for the run-time lookup of pivot's data (logs/data_dir.hpp) and its two users: the robot
// URDF folder (sim/data_dir.hpp) and the shipped model (inference/default_model.hpp). The
// installed layout, found beside an installed executable, is the install_embed test's.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "pivot/inference/default_model.hpp"
#include "pivot/logs/data_dir.hpp"
#include "pivot/sim/data_dir.hpp"

namespace {

// Sets (or, with nullopt, unsets) PIVOT_DATA_DIR for one test and restores it after.
class DataDirEnv : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const char* v = std::getenv("PIVOT_DATA_DIR")) saved_ = v;
  }
  void TearDown() override { set(saved_); }
  static void set(const std::optional<std::string>& value) {
    if (value)
      ASSERT_EQ(setenv("PIVOT_DATA_DIR", value->c_str(), 1), 0);
    else
      ASSERT_EQ(unsetenv("PIVOT_DATA_DIR"), 0);
  }

 private:
  std::optional<std::string> saved_;
};

TEST_F(DataDirEnv, TheVariableIsTakenAsItIs) {
  set("/opt/elsewhere/share/pivot");
  EXPECT_EQ(pivot::logs::installed_data_dir(), "/opt/elsewhere/share/pivot");
  EXPECT_EQ(pivot::logs::data_dir("sim", "/src/sim/data"), "/opt/elsewhere/share/pivot/sim");
  EXPECT_EQ(pivot::sim::sim_data_dir(), "/opt/elsewhere/share/pivot/sim");
  EXPECT_EQ(pivot::sim::robot_urdf_path("panda.urdf"), "/opt/elsewhere/share/pivot/sim/panda.urdf");
  EXPECT_EQ(pivot::inference::default_model_path(),
            "/opt/elsewhere/share/pivot/models/precondition_skill_medium.pvw");
}

TEST_F(DataDirEnv, AnAbsoluteUrdfStaysAsItIs) {
  set("/opt/elsewhere/share/pivot");
  EXPECT_EQ(pivot::sim::robot_urdf_path("/robots/arm.urdf"), "/robots/arm.urdf");
}

// The test binary lies in the build tree, with no share/pivot beside it: the source tree's data.
TEST_F(DataDirEnv, TheBuildTreeFindsTheSourceTree) {
  for (const std::optional<std::string>& unset :
       {std::optional<std::string>(), std::optional<std::string>("")}) {
    set(unset);
    EXPECT_EQ(pivot::logs::installed_data_dir(), "");
    EXPECT_EQ(pivot::logs::data_dir("sim", "/src/sim/data"), "/src/sim/data");
    EXPECT_TRUE(std::filesystem::is_regular_file(pivot::sim::robot_urdf_path("panda.urdf")))
        << pivot::sim::robot_urdf_path("panda.urdf");
    EXPECT_TRUE(std::filesystem::is_regular_file(pivot::inference::default_model_path()))
        << pivot::inference::default_model_path();
  }
}

}  // namespace
