// `pivot sim push`: push a scene's object with the fingertip in the contact engine, driven by a
// velocity command through the execution law, with the arm following; log every control step.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/physics.hpp"
#include "pivot/sim/physics_log.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::tools {

namespace {

void check(const logs::Status& s, const std::string& what) {
  if (!s.is_ok()) throw CommandError(what + ": " + s.message());
}

}  // namespace

void push_object(const sim::Scene& scene, logs::Recorder& rec, std::uint64_t t0_ns, double speed,
                 double duration, const std::string& png_dir) {
  if (scene.objects.empty()) throw CommandError("push: the scene has no object");
  if (!(speed > 0 && speed <= 0.5)) throw CommandError("push: --speed must be in (0, 0.5] m/s");
  if (!(duration > 0 && duration <= 60))
    throw CommandError("push: --duration must be in (0, 60] s");
  // The fingertip starts in front of the object (towards the opening, S −y), 2 cm above the
  // floor or at half the object's height, and pushes into the shelf.
  const Eigen::Isometry3d X_WS = scene.shelf.X_WS();
  const sim::SceneObject& o = scene.objects[0];
  const Eigen::Isometry3d X_SO = X_WS.inverse() * o.X_WO;
  double y_min = 1e9, z_max = -1e9;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d corner((i & 1 ? 0.5 : -0.5) * o.dimensions.x(),
                                 (i & 2 ? 0.5 : -0.5) * o.dimensions.y(),
                                 (i & 4 ? 0.5 : -0.5) * o.dimensions.z());
    const Eigen::Vector3d p = X_SO * corner;
    y_min = std::min(y_min, p.y()), z_max = std::max(z_max, p.z());
  }
  sim::FingertipSpec tip;
  Eigen::Isometry3d X_WF =
      X_WS * Eigen::Translation3d(X_SO.translation().x(), y_min - tip.radius - 0.002,
                                  std::min(0.02, z_max / 2));
  // The tip frame points into the shelf (z along S y), as the hand reaches in.
  X_WF.linear() =
      X_WS.linear() * Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  sim::PhysicsOptions options;
  options.inertia = true;
  sim::PhysicsModel model;
  check(sim::build_physics_model(scene, options, &tip, X_WF, model), "physics");
  sim::PhysicsData data(model);
  check(sim::set_command(model, data,
                         sim::HfvcCommand::velocity(X_WS.linear() * Eigen::Vector3d(0, speed, 0))),
        "command");
  check(sim::log_physics_state(rec, model, data, true, t0_ns), "log");
  const int steps = static_cast<int>(std::lround(duration / options.control_dt));
  const Eigen::Isometry3d X_start = data.X_WO(model, 0);
  for (int i = 0; i < steps; ++i) {
    check(sim::step(model, data), "physics");
    check(sim::log_physics_state(rec, model, data, false, t0_ns), "log");
  }
  const Eigen::Isometry3d X_end = data.X_WO(model, 0);
  if (!png_dir.empty() && !scene.cameras.empty()) {
    std::filesystem::create_directories(png_dir);
    sim::RgbaImage image;
    check(sim::render_physics_image(model, data, scene.cameras.front(), image), "push image");
    const std::string path = png_dir + "/push_" + scene.cameras.front().name + ".png";
    check(sim::write_png(path, image), "push image");
    std::printf("debug image: %s (contacts, forces and the command at the end of the push)\n",
                path.c_str());
  }
  std::printf(
      "push: %s moved %.1f mm and tilted %.1f deg in %.1f s at %.0f mm/s; %zu contacts, "
      "%llu of %llu solver steps unconverged, max penetration %.2f mm, %llu IK misses\n",
      o.name.c_str(), 1e3 * (X_end.translation() - X_start.translation()).norm(),
      std::acos(std::clamp(X_end.linear().col(2).dot(X_start.linear().col(2)), -1.0, 1.0)) * 180 /
          M_PI,
      duration, speed * 1e3, data.contacts.size(),
      static_cast<unsigned long long>(data.diagnostics.unconverged_steps),
      static_cast<unsigned long long>(data.diagnostics.solver_steps),
      1e3 * data.diagnostics.max_penetration,
      static_cast<unsigned long long>(data.diagnostics.ik_failures));
}

void add_push_command(CLI::App& sim) {
  struct Args {
    std::uint64_t seed = 1;
    std::string out = "push.mcap", scene_file, png_dir;
    double speed = 0.02, duration = 2.0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* push = sim.add_subcommand(
      "push", "Push a scene's object with the fingertip in the contact engine and log each step");
  push->add_option("--seed", a->seed, "random seed of the sampled scene")->capture_default_str();
  push->add_option("--scene", a->scene_file, "use this scene file instead of sampling one");
  push->add_option("--out,-o", a->out, "MCAP log to write")->capture_default_str();
  push->add_option("--speed", a->speed, "push speed, m/s")->capture_default_str();
  push->add_option("--duration", a->duration, "seconds to push")->capture_default_str();
  push->add_option("--png-dir", a->png_dir, "also draw the end of the push here");
  push->callback([a] {
    sim::Scene s;
    scene_from_file_or_seed(a->scene_file, a->seed, s);
    logs::Recorder rec;
    open_run_log(rec, a->out, "pivot sim push", s.seed);
    push_object(s, rec, 0, a->speed, a->duration, a->png_dir);
    check(rec.close(), "log");
    std::printf("wrote %s\n", a->out.c_str());
  });
}

}  // namespace pivot::tools
