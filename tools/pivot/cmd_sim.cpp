// `pivot sim scene` and `pivot render`: generate, capture and log simulated shelf scenes, and draw
// debug images of a scene file or of a logged scene.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "foxglove/PoseInFrame.pb.h"
#include "pivot/RunInfo.pb.h"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/perception_log.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/render.hpp"
#include "pivot/sim/scene_log.hpp"
#include "skill_run.hpp"

namespace pivot::tools {

namespace {

void check(const logs::Status& s, const std::string& what) {
  if (!s.is_ok()) throw CommandError(what + ": " + s.message());
}

void print_scene(const sim::Scene& s, const sim::SceneCapture& cap) {
  const char* variants[] = {"back wall", "no back wall", "middle wall", "corner"};
  std::printf("scene seed %llu: shelf %.3f x %.3f x %.3f m (%s), yaw %.1f deg\n",
              static_cast<unsigned long long>(s.seed), s.shelf.inner_length, s.shelf.depth,
              s.shelf.height, variants[static_cast<int>(s.shelf.variant)],
              s.shelf.yaw * 180 / M_PI);
  for (const auto& o : s.objects) {
    const Eigen::Vector3d p = o.X_WO.translation();
    std::printf("object %s: %.1f x %.1f x %.1f mm, %.0f g, at (%.3f, %.3f, %.3f) m\n",
                o.name.c_str(), o.dimensions.x() * 1e3, o.dimensions.y() * 1e3,
                o.dimensions.z() * 1e3, o.mass * 1e3, p.x(), p.y(), p.z());
  }
  std::printf(
      "cameras: %zu; returns %zu, fused cloud %zu points after cropping and %s voxels (%zu "
      "non-finite dropped)\n",
      s.cameras.size(), cap.deprojection.points_out, cap.fused.size(), "3 mm",
      cap.deprojection.non_finite);
}

}  // namespace

namespace {

// Perceives the fused cloud; prints the estimate beside the truth. False when perception refused.
bool perceive_capture(const sim::Scene& scene, const sim::SceneCapture& cap, PerceptionResult& r) {
  const logs::Status st = perceive(cap.fused.positions, {}, r);
  if (!st.is_ok()) {
    std::printf("perception: %s\n", st.message().c_str());
    return false;
  }
  std::printf("estimate: %s\n", describe(r.object).c_str());
  if (!scene.objects.empty()) {
    const ObjectPrimitive truth = sim::true_primitive(scene.objects[0]);
    const PrimitiveError e = compare_primitives(r.object, truth);
    std::printf("truth:    %s\n", describe(truth).c_str());
    std::printf(
        "error:    position %.1f mm, rotation %.2f deg, dimensions %.1f mm, shape %s; %zu planes, "
        "%zu contact candidates\n",
        e.position_error * 1e3, e.rotation_error * 180 / M_PI, e.max_dimension_error * 1e3,
        e.type_matches ? "right" : "WRONG", r.planes.size(), r.contacts.size());
  }
  return true;
}

// The estimate drawn into the debug images: the primitive's box and the contact candidates.
sim::MarkerList estimate_markers(const PerceptionResult& r) {
  sim::MarkerList m;
  m.add_box(r.object.X_WO, r.object.dimensions, {1.0f, 0.85f, 0.1f, 1.0f},
            sim::BoxStyle::kWireframe, 2.0f);
  for (const ContactCandidate& c : r.contacts) {
    m.add_point(
        c.p_WC,
        c.in_contact ? sim::Rgba{1.0f, 0.1f, 0.1f, 1.0f} : sim::Rgba{0.1f, 0.1f, 0.1f, 1.0f}, 4.0f);
  }
  return m;
}

}  // namespace

void write_scene_log(const sim::Scene& scene, const std::string& out, const std::string& png_dir,
                     bool with_perception, double push_seconds, bool with_skill) {
  sim::SceneCapture cap;
  check(sim::capture_scene(scene, {}, cap), "capturing the scene");
  print_scene(scene, cap);
  PerceptionResult estimate;
  const bool perceived = with_perception && perceive_capture(scene, cap, estimate);
  const sim::MarkerList extra = perceived ? estimate_markers(estimate) : sim::MarkerList();
  std::vector<sim::RgbaImage> debug;
  check(sim::render_debug_images(scene, cap, debug, &extra), "rendering debug images");
  logs::Recorder rec;
  open_run_log(rec, out, with_perception ? "pivot demo" : "pivot sim scene", scene.seed);
  check(sim::log_scene(rec, scene, cap, debug, 0), "logging the scene");
  if (perceived) check(log_perception(rec, estimate, cap.fused.positions, 0), "logging perception");
  // The push is logged from t = 1 s on, after the captured scene.
  if (push_seconds > 0) push_object(scene, rec, 1'000'000'000, 0.02, push_seconds, png_dir);
  // The skill, like the push, from t = 1 s on.
  SkillOutcome skill;
  if (with_skill && perceived) {
    SkillRunOptions options;
    options.perceived = &estimate;
    options.png_dir = png_dir;
    try {
      skill = run_skill(scene, options, &rec, 1'000'000'000);
    } catch (const CommandError& e) {
      std::printf("%s (no skill executed)\n", e.what());
    }
  }
  check(rec.close(), "log");
  if (skill.index >= 0) print_skill_outcome(skill);
  if (!png_dir.empty()) {
    std::filesystem::create_directories(png_dir);
    for (std::size_t i = 0; i < debug.size(); ++i) {
      const std::string path = png_dir + "/" + scene.cameras[i].name + ".png";
      check(sim::write_png(path, debug[i]), "debug image");
      std::printf("debug image: %s\n", path.c_str());
    }
  }
  std::printf("wrote %s\n", out.c_str());
}

namespace {

// The scene a file names: a scene JSON file, or a log holding one (object pose as of `time_s`).
sim::Scene scene_of(const std::string& path, double time_s) {
  sim::Scene scene;
  const bool is_log = path.size() > 5 && path.substr(path.size() - 5) == ".mcap";
  if (!is_log) {
    check(sim::load_scene(path, scene), "scene");
    return scene;
  }
  check(sim::scene_from_log(path, scene), "log");
  logs::McapReader reader;
  check(reader.open(path), path);
  logs::ReadMessagesOptions o;
  o.topics = {"/truth/object"};
  o.end_time = static_cast<std::uint64_t>(time_s * 1e9) + 1;
  std::size_t k = 0;
  check(reader.read_messages(o,
                             [&](const logs::MessageEvent& e) {
                               foxglove::PoseInFrame pose;
                               if (!pose.ParseFromArray(e.message.data.data(),
                                                        static_cast<int>(e.message.data.size())) ||
                                   scene.objects.empty())
                                 return true;
                               const auto& p = pose.pose();
                               Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
                               X.translation() = Eigen::Vector3d(p.position().x(), p.position().y(),
                                                                 p.position().z());
                               X.linear() =
                                   Eigen::Quaterniond(p.orientation().w(), p.orientation().x(),
                                                      p.orientation().y(), p.orientation().z())
                                       .normalized()
                                       .toRotationMatrix();
                               scene.objects[k % scene.objects.size()].X_WO = X;
                               ++k;
                               return true;
                             }),
        path);
  return scene;
}

void render(const std::string& in, double time_s, const std::string& camera,
            const std::string& out) {
  const sim::Scene scene = scene_of(in, time_s);
  sim::SceneCapture cap;
  check(sim::capture_scene(scene, {}, cap), "capturing the scene");
  std::vector<sim::RgbaImage> images;
  check(sim::render_debug_images(scene, cap, images), "rendering");
  bool any = false;
  std::filesystem::create_directories(out);
  for (std::size_t i = 0; i < images.size(); ++i) {
    if (!camera.empty() && scene.cameras[i].name != camera) continue;
    const std::string path = out + "/" + scene.cameras[i].name + ".png";
    check(sim::write_png(path, images[i]), "render");
    std::printf("%s\n", path.c_str());
    any = true;
  }
  if (!any) throw CommandError("render: the scene has no camera named \"" + camera + "\"");
}

}  // namespace

void add_sim_commands(CLI::App& app) {
  CLI::App* sim = app.add_subcommand("sim", "Simulated shelf scenes");
  sim->require_subcommand(1);
  add_push_command(*sim);
  struct SceneArgs {
    std::uint64_t seed = 1;
    std::string out = "scene.mcap", scene_file, save, png_dir;
    bool no_noise = false, perceive = false;
  };
  auto a = std::make_shared<SceneArgs>();
  CLI::App* scene = sim->add_subcommand(
      "scene", "Sample (or load) a scene, capture it with the camera rig and log it");
  scene->add_option("--seed", a->seed, "random seed of the scene")->capture_default_str();
  scene->add_option("--out,-o", a->out, "MCAP log to write")->capture_default_str();
  scene->add_option("--scene", a->scene_file, "use this scene file instead of sampling one");
  scene->add_option("--save-scene", a->save, "also write the scene file here");
  scene->add_option("--png-dir", a->png_dir, "also write each camera's debug image here");
  scene->add_flag("--no-noise", a->no_noise, "ideal depth (noise model off)");
  scene->add_flag("--perceive", a->perceive, "also run perception and log its estimate");
  scene->callback([a] {
    sim::Scene s;
    scene_from_file_or_seed(a->scene_file, a->seed, s);
    if (a->no_noise) s.depth_noise = false;
    if (!a->save.empty()) check(sim::save_scene(s, a->save), "saving the scene");
    write_scene_log(s, a->out, a->png_dir, a->perceive);
  });

  struct RenderArgs {
    std::string in, camera, out = "render";
    double time = 0;
  };
  auto r = std::make_shared<RenderArgs>();
  CLI::App* rend = app.add_subcommand(
      "render", "Render debug images of a scene file (.json) or a logged scene (.mcap)");
  rend->add_option("input", r->in, "scene file or MCAP log")->required();
  rend->add_option("--time", r->time, "log time in seconds (logs only)");
  rend->add_option("--camera", r->camera, "only this camera");
  rend->add_option("--out,-o", r->out, "folder for the PNG images")->capture_default_str();
  rend->callback([r] { render(r->in, r->time, r->camera, r->out); });
}

}  // namespace pivot::tools
