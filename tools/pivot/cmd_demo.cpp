// `pivot demo`: the main job until the simulator lands. Writes a demonstration log of synthetic
// data (a shelf, a sugar box sliding along its floor, a sampled point cloud, scene markers) through
// the real recorder, then prints the log's summary.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "commands.hpp"
#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/Log.pb.h"
#include "foxglove/PointCloud.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "pivot/RunInfo.pb.h"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/recorder.hpp"

namespace pivot::tools {

namespace {

// Shelf and object from the published data-generation configuration (metres).
constexpr double kShelfLength = 0.475, kShelfDepth = 0.19, kShelfHeight = 0.315;
constexpr double kWall = 0.015, kBottom = 0.02;
constexpr double kBox[3] = {0.1763, 0.0927, 0.0451};  // sugar box lying flat, x along the opening
constexpr int kSteps = 50;
constexpr double kDt = 0.1;  // seconds between demo frames

struct Box {
  const char* id;
  double center[3];
  double size[3];
};

void set_timestamp(google::protobuf::Timestamp* t, std::uint64_t ns) {
  t->set_seconds(static_cast<std::int64_t>(ns / 1000000000ull));
  t->set_nanos(static_cast<std::int32_t>(ns % 1000000000ull));
}

void set_pose(foxglove::Pose* p, double x, double y, double z) {
  p->mutable_position()->set_x(x), p->mutable_position()->set_y(y), p->mutable_position()->set_z(z);
  p->mutable_orientation()->set_w(1.0);
}

// The shelf's floor, side walls and back wall in the shelf frame S (origin at the floor's top
// centre, x along the opening, y into the shelf, z up).
std::vector<Box> shelf_boxes() {
  const double l = kShelfLength, d = kShelfDepth, h = kShelfHeight;
  return {{"floor", {0, d / 2, -kBottom / 2}, {l + 2 * kWall, d + kWall, kBottom}},
          {"left_wall", {-(l + kWall) / 2, d / 2, h / 2}, {kWall, d + kWall, h}},
          {"right_wall", {(l + kWall) / 2, d / 2, h / 2}, {kWall, d + kWall, h}},
          {"back_wall", {0, d + kWall / 2, h / 2}, {l, kWall, h}}};
}

// Points on the faces of an axis-aligned box that a camera in front (-y) and above can see.
void sample_box(const Box& b, int n, std::mt19937& rng, double noise, std::vector<float>& xyz) {
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::normal_distribution<double> g(0.0, noise);
  for (int i = 0; i < n; ++i) {
    double p[3] = {u(rng) * b.size[0], u(rng) * b.size[1], u(rng) * b.size[2]};
    const int face = i % 2;  // top face or front face
    if (face == 0)
      p[2] = b.size[2] / 2;
    else
      p[1] = -b.size[1] / 2;
    for (int k = 0; k < 3; ++k) xyz.push_back(static_cast<float>(b.center[k] + p[k] + g(rng)));
  }
}

foxglove::PointCloud make_cloud(const std::vector<Box>& boxes, std::mt19937& rng,
                                std::uint64_t t_ns) {
  std::vector<float> xyz;
  for (const Box& b : boxes) sample_box(b, 1500, rng, 0.001, xyz);
  foxglove::PointCloud cloud;
  set_timestamp(cloud.mutable_timestamp(), t_ns);
  cloud.set_frame_id("shelf");
  set_pose(cloud.mutable_pose(), 0, 0, 0);
  cloud.set_point_stride(12);
  const char* names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    auto* f = cloud.add_fields();
    f->set_name(names[k]);
    f->set_offset(4 * k);
    f->set_type(foxglove::PackedElementField::FLOAT32);
  }
  cloud.set_data(
      std::string(reinterpret_cast<const char*>(xyz.data()), xyz.size() * sizeof(float)));
  return cloud;
}

void add_cube(foxglove::SceneEntity* e, const Box& b, double r, double g, double bl, double a) {
  auto* c = e->add_cubes();
  set_pose(c->mutable_pose(), b.center[0], b.center[1], b.center[2]);
  c->mutable_size()->set_x(b.size[0]), c->mutable_size()->set_y(b.size[1]),
      c->mutable_size()->set_z(b.size[2]);
  c->mutable_color()->set_r(r), c->mutable_color()->set_g(g), c->mutable_color()->set_b(bl),
      c->mutable_color()->set_a(a);
}

foxglove::SceneUpdate make_scene(const std::vector<Box>& shelf, const Box& object,
                                 std::uint64_t t_ns) {
  foxglove::SceneUpdate update;
  auto* s = update.add_entities();
  set_timestamp(s->mutable_timestamp(), t_ns);
  s->set_frame_id("shelf");
  s->set_id("shelf");
  for (const Box& b : shelf) add_cube(s, b, 0.6, 0.45, 0.3, 0.5);
  auto* o = update.add_entities();
  set_timestamp(o->mutable_timestamp(), t_ns);
  o->set_frame_id("shelf");
  o->set_id("object");
  add_cube(o, object, 0.9, 0.8, 0.2, 1.0);
  auto* arrow = o->add_arrows();  // the push direction, from the fingertip's side
  set_pose(arrow->mutable_pose(), object.center[0] - object.size[0] / 2 - 0.08, object.center[1],
           object.center[2]);
  arrow->set_shaft_length(0.05), arrow->set_shaft_diameter(0.006), arrow->set_head_length(0.02),
      arrow->set_head_diameter(0.012);
  arrow->mutable_color()->set_r(0.1), arrow->mutable_color()->set_g(0.8),
      arrow->mutable_color()->set_a(1.0);
  auto* text = o->add_texts();
  set_pose(text->mutable_pose(), object.center[0], object.center[1], object.center[2] + 0.06);
  text->set_billboard(true), text->set_font_size(0.02), text->set_text("sugar box (synthetic)");
  text->mutable_color()->set_r(1), text->mutable_color()->set_g(1), text->mutable_color()->set_b(1),
      text->mutable_color()->set_a(1);
  return update;
}

foxglove::FrameTransforms make_transforms(const Box& object, double shelf_yaw, std::uint64_t t_ns) {
  foxglove::FrameTransforms tfs;
  auto* ws = tfs.add_transforms();
  set_timestamp(ws->mutable_timestamp(), t_ns);
  ws->set_parent_frame_id("world"), ws->set_child_frame_id("shelf");
  ws->mutable_translation()->set_x(0.0), ws->mutable_translation()->set_y(0.45),
      ws->mutable_translation()->set_z(0.1);
  ws->mutable_rotation()->set_z(std::sin(shelf_yaw / 2)),
      ws->mutable_rotation()->set_w(std::cos(shelf_yaw / 2));
  auto* so = tfs.add_transforms();
  set_timestamp(so->mutable_timestamp(), t_ns);
  so->set_parent_frame_id("shelf"), so->set_child_frame_id("object");
  so->mutable_translation()->set_x(object.center[0]),
      so->mutable_translation()->set_y(object.center[1]);
  so->mutable_translation()->set_z(object.center[2]);
  so->mutable_rotation()->set_w(1.0);
  return tfs;
}

void check(const logs::Status& s, const char* what) {
  if (!s.is_ok()) throw CommandError(std::string(what) + ": " + s.message());
}

void run_demo(const std::string& out, std::uint64_t seed) {
  std::mt19937 rng(static_cast<std::uint32_t>(seed));
  std::uniform_real_distribution<double> yaw_dist(-10.0 * M_PI / 180, 10.0 * M_PI / 180);
  const double shelf_yaw = yaw_dist(rng);
  logs::Recorder rec;
  check(rec.open(out), "demo");

  pivot::RunInfo info;
  info.set_command("pivot demo"), info.set_seed(seed), info.set_version("0.1.0");
  auto* kv = info.add_parameters();
  kv->set_key("content"), kv->set_value("synthetic demonstration data; the simulator replaces it");
  set_timestamp(info.mutable_start_time(), 0);
  check(rec.write("/run/info", info, 0), "demo");
  check(rec.metadata({"scene",
                      {{"shelf_length_m", std::to_string(kShelfLength)},
                       {"shelf_depth_m", std::to_string(kShelfDepth)},
                       {"shelf_height_m", std::to_string(kShelfHeight)},
                       {"object", "sugar box"},
                       {"seed", std::to_string(seed)}}}),
        "demo");

  const std::vector<Box> shelf = shelf_boxes();
  Box object{"object", {-0.12, 0.08, kBox[2] / 2}, {kBox[0], kBox[1], kBox[2]}};
  for (int step = 0; step < kSteps; ++step) {
    const std::uint64_t t =
        static_cast<std::uint64_t>(step) * static_cast<std::uint64_t>(kDt * 1e9);
    object.center[0] = -0.12 + 0.002 * step;  // slides 2 cm/s along the opening
    std::vector<Box> visible = shelf;
    visible.push_back(object);
    check(rec.write("/tf", make_transforms(object, shelf_yaw, t), t), "demo");
    check(rec.write("/scene", make_scene(shelf, object, t), t), "demo");
    check(rec.write("/perception/cloud", make_cloud(visible, rng, t), t), "demo");
    if (step % 10 == 0) {
      foxglove::Log line;
      set_timestamp(line.mutable_timestamp(), t);
      line.set_level(foxglove::Log::INFO), line.set_name("demo");
      line.set_message("step " + std::to_string(step) +
                       ": object at x = " + std::to_string(object.center[0]) + " m");
      check(rec.write("/log", line, t), "demo");
    }
  }
  const std::string scene_json = "{\"shelf\":{\"length\":" + std::to_string(kShelfLength) +
                                 ",\"depth\":" + std::to_string(kShelfDepth) +
                                 ",\"height\":" + std::to_string(kShelfHeight) +
                                 "},\"seed\":" + std::to_string(seed) + "}";
  check(rec.attach({0, 0, "scene.json", "application/json",
                    logs::Bytes(scene_json.begin(), scene_json.end()), 0}),
        "demo");
  check(rec.close(), "demo");
  std::printf("wrote %s\n", out.c_str());
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto out = std::make_shared<std::string>("demo.mcap");
  auto seed = std::make_shared<std::uint64_t>(1);
  CLI::App* demo = app.add_subcommand(
      "demo", "Write a demonstration log of synthetic shelf data and print its summary");
  demo->add_option("--out,-o", *out, "MCAP file to write")->capture_default_str();
  demo->add_option("--seed", *seed, "random seed")->capture_default_str();
  demo->callback([out, seed] {
    run_demo(*out, *seed);
    print_log_summary(*out);
  });
}

}  // namespace pivot::tools
