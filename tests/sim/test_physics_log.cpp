// Recording the contact engine: the same run gives the same log bytes, the log holds every step
// with states that decode back to the engine's, and the debug markers draw contacts and forces.
// The logs are also read by the independent Node reader (tests/node).
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "foxglove/SceneUpdate.pb.h"
#include "pivot/SimState.pb.h"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/physics_log.hpp"
#include "pivot/sim/render.hpp"

namespace pivot::sim {
namespace {

Eigen::Isometry3d at(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

struct PushRun {
  PhysicsModel model;
  PhysicsData data;
};

// A box pushed along the floor towards a wall for 1 s, logged every control step.
PushRun logged_push(const std::string& path) {
  PhysicsOptions o;
  o.inertia = true;
  PushRun r{PhysicsModel(o), {}};
  EXPECT_TRUE(r.model.add_static_box("floor", at(0, 0, -0.05), {1, 1, 0.1}, Material::kShelfBottom)
                  .is_ok());
  EXPECT_TRUE(r.model.add_static_box("wall", at(0.2, 0, 0.1), {0.02, 1, 0.2}, Material::kShelfWall)
                  .is_ok());
  EXPECT_TRUE(r.model.add_box("box", {0.09, 0.17, 0.045}, 0.5, at(0.1, 0, 0.0225)).is_ok());
  EXPECT_TRUE(r.model.add_fingertip(FingertipSpec{}, at(0.1 - 0.045 - 0.0051, 0, 0.02)).is_ok());
  r.data = PhysicsData(r.model);
  EXPECT_TRUE(set_command(r.model, r.data, HfvcCommand::velocity({0.03, 0, 0})).is_ok());
  logs::Recorder rec;
  EXPECT_TRUE(rec.open(path).is_ok());
  EXPECT_TRUE(log_physics_state(rec, r.model, r.data, true).is_ok());
  for (int i = 0; i < 100; ++i) {
    EXPECT_TRUE(step(r.model, r.data).is_ok());
    EXPECT_TRUE(log_physics_state(rec, r.model, r.data, false).is_ok());
  }
  EXPECT_TRUE(rec.close().is_ok());
  return r;
}

std::string bytes_of(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

TEST(PhysicsLog, TheSameRunGivesTheSameBytes) {
  const std::string a = std::string(PIVOT_TEST_LOG_DIR) + "/physics_push.mcap";
  const std::string b = std::string(PIVOT_TEST_SCRATCH_DIR) + "/physics_push_again.mcap";
  logged_push(a);
  logged_push(b);
  const std::string x = bytes_of(a), y = bytes_of(b);
  ASSERT_GT(x.size(), 1000u);
  EXPECT_TRUE(x == y) << "logs of the same run differ";
}

TEST(PhysicsLog, EveryStepIsLoggedAndDecodesToTheEngineState) {
  const std::string path = std::string(PIVOT_TEST_SCRATCH_DIR) + "/physics_push_read.mcap";
  const PushRun r = logged_push(path);
  logs::McapReader reader;
  ASSERT_TRUE(reader.open(path).is_ok());
  int world = 0, states = 0, static_entities = 0;
  pivot::SimState last;
  ASSERT_TRUE(
      reader
          .read_messages(
              {},
              [&](const logs::MessageEvent& e) {
                const auto& bytes = e.message.data;
                if (e.channel.topic == "/sim/world") {
                  foxglove::SceneUpdate u;
                  EXPECT_TRUE(u.ParseFromArray(bytes.data(), static_cast<int>(bytes.size())));
                  for (const auto& ent : u.entities())
                    static_entities += ent.id() == "geometry/wall";
                  ++world;
                } else if (e.channel.topic == "/sim/state") {
                  EXPECT_TRUE(last.ParseFromArray(bytes.data(), static_cast<int>(bytes.size())));
                  ++states;
                }
                return true;
              })
          .is_ok());
  EXPECT_EQ(world, 101);
  EXPECT_EQ(states, 101);
  EXPECT_EQ(static_entities, 1);  // the shelf is sent once
  EXPECT_NEAR(last.time(), 1.0, 1e-9);
  ASSERT_EQ(last.bodies_size(), 2);
  const Eigen::Vector3d p = r.data.X_WO(r.model, 0).translation();
  EXPECT_DOUBLE_EQ(last.bodies(0).pose().position().x(), p.x());
  EXPECT_DOUBLE_EQ(last.bodies(0).pose().position().z(), p.z());
  ASSERT_EQ(last.contacts_size(), static_cast<int>(r.data.contacts.size()));
  EXPECT_DOUBLE_EQ(last.contacts(0).force().z(), r.data.contacts[0].force_W().z());
  ASSERT_EQ(last.applied_wrench_size(), 6);
  EXPECT_DOUBLE_EQ(last.applied_wrench(0), r.data.applied_wrench_W[0]);
  EXPECT_EQ(last.n_velocity(), 6);
  EXPECT_EQ(last.solver_steps(), r.data.diagnostics.solver_steps);
}

TEST(PhysicsLog, MarkersDrawEveryContactAndTheFingertip) {
  const PushRun r = logged_push(std::string(PIVOT_TEST_SCRATCH_DIR) + "/physics_push_markers.mcap");
  MarkerList markers;
  add_physics_markers(r.model, r.data, markers);
  EXPECT_TRUE(markers.status().is_ok()) << markers.status().message();
  int points = 0;
  for (const auto& b : markers.batches())
    points += b.primitive == MarkerList::Primitive::kPoints ? b.count : 0;
  EXPECT_EQ(points, static_cast<int>(r.data.contacts.size()));
  EXPECT_GT(markers.batches().size(), r.data.contacts.size());  // plus arrows and the tip
}

}  // namespace
}  // namespace pivot::sim
