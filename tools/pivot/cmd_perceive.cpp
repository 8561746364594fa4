// `pivot perceive IN.mcap|IN.pcd|IN.ply --out OUT.mcap`: runs perception on a logged scene's fused
// cloud or on a PCD/PLY file (world frame, metres) and logs the estimate (and the cloud it came
// from); prints it beside the ground truth where the log has it.
#include <CLI/CLI.hpp>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "commands.hpp"
#include "foxglove/PointCloud.pb.h"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/perception_log.hpp"
#include "pivot/point_cloud_io.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/scene_log.hpp"

namespace pivot::tools {

namespace {

void check(const logs::Status& s, const std::string& what) {
  if (!s.is_ok()) throw CommandError(what + ": " + s.message());
}

// x, y, z (float32) of every point of a Foxglove point cloud, in its frame (pivot logs: world).
std::vector<Eigen::Vector3f> decode_cloud(const foxglove::PointCloud& c) {
  int offset[3] = {-1, -1, -1};
  for (const auto& f : c.fields()) {
    const int k = f.name() == "x" ? 0 : f.name() == "y" ? 1 : f.name() == "z" ? 2 : -1;
    if (k < 0) continue;
    if (f.type() != foxglove::PackedElementField::FLOAT32)
      throw CommandError("point cloud field " + f.name() + " is not float32");
    offset[k] = static_cast<int>(f.offset());
  }
  if (offset[0] < 0 || offset[1] < 0 || offset[2] < 0)
    throw CommandError("point cloud has no x, y and z fields");
  const std::size_t stride = c.point_stride();
  if (stride < 12)
    throw CommandError("point cloud stride " + std::to_string(stride) + " is too small");
  const std::string& d = c.data();
  std::vector<Eigen::Vector3f> out(d.size() / stride);
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (static_cast<std::size_t>(offset[k]) + 4 > stride)
        throw CommandError("point cloud field offset past the stride");
      std::memcpy(&out[i][k], d.data() + i * stride + offset[k], 4);
    }
  }
  return out;
}

// The input's extension, lower-case: ".pcd", ".ply" or ".mcap"; any other is refused by name.
std::string input_extension(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  std::string lower = ext;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == ".pcd" || lower == ".ply" || lower == ".mcap") return lower;
  throw CommandError(path + ": " +
                     (ext.empty() ? "no extension" : "unknown extension '" + ext + "'") +
                     " (perceive reads .pcd, .ply and .mcap files)");
}

// A PCD or PLY file: read, perceive, log the estimate and the segmented cloud.
void run_file(const std::string& in, const std::string& out) {
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  check(read_point_cloud_file(in, points, info), "reading");
  std::printf("read %s (%s): %lld points declared, %lld non-finite dropped\n", in.c_str(),
              info.format.c_str(), static_cast<long long>(info.declared),
              static_cast<long long>(info.dropped_non_finite));
  PerceptionResult r;
  logs::Status s = perceive(points, {}, r);
  // Perception counts only the non-finite points it drops itself; the reader dropped the file's.
  if (info.dropped_non_finite > 0)
    s = s.with_context("the file's " + std::to_string(info.dropped_non_finite) +
                       " non-finite points were dropped by the reader");
  check(s, "perception");
  std::printf(
      "perceived %zu points: %zu object, %zu environment, %zu planes, %zu contact candidates\n",
      points.size(), r.object_indices.size(), r.environment_indices.size(), r.planes.size(),
      r.contacts.size());
  std::printf("estimate: %s\n", describe(r.object).c_str());
  logs::Recorder rec;
  open_run_log(rec, out, "perceive " + in, 0);
  check(log_perception(rec, r, points, 0), "log");
  check(rec.close(), "log");
  std::printf("wrote %s\n", out.c_str());
}

void run(const std::string& in, const std::string& out, const std::string& topic) {
  if (input_extension(in) != ".mcap") return run_file(in, out);
  logs::McapReader reader;
  check(reader.open(in), in);
  foxglove::PointCloud cloud;
  bool found = false;
  std::uint64_t t = 0;
  logs::ReadMessagesOptions o;
  o.topics = {topic};
  check(reader.read_messages(o,
                             [&](const logs::MessageEvent& e) {
                               found = cloud.ParseFromArray(
                                   e.message.data.data(), static_cast<int>(e.message.data.size()));
                               t = e.message.log_time;
                               return false;  // the first cloud
                             }),
        in);
  if (!found) throw CommandError(in + " has no readable point cloud on " + topic);
  const std::vector<Eigen::Vector3f> points = decode_cloud(cloud);
  PerceptionResult r;
  check(perceive(points, {}, r), "perception");
  std::printf(
      "perceived %zu points: %zu object, %zu environment, %zu planes, %zu contact candidates\n",
      points.size(), r.object_indices.size(), r.environment_indices.size(), r.planes.size(),
      r.contacts.size());
  std::printf("estimate: %s\n", describe(r.object).c_str());
  sim::Scene scene;
  const bool has_scene = sim::scene_from_log(in, scene).is_ok();
  if (has_scene && !scene.objects.empty()) {
    const ObjectPrimitive truth = sim::true_primitive(scene.objects[0]);
    const PrimitiveError e = compare_primitives(r.object, truth);
    std::printf("truth:    %s\n", describe(truth).c_str());
    std::printf("error:    position %.1f mm, rotation %.2f deg, dimensions %.1f mm, shape %s\n",
                e.position_error * 1e3, e.rotation_error * 180 / M_PI, e.max_dimension_error * 1e3,
                e.type_matches ? "right" : "WRONG");
  }
  logs::Recorder rec;
  open_run_log(rec, out, "perceive " + in, has_scene ? scene.seed : 0);
  check(rec.write(topic, cloud, t), "log");
  check(log_perception(rec, r, points, t), "log");
  check(rec.close(), "log");
  std::printf("wrote %s\n", out.c_str());
}

}  // namespace

void add_perceive_command(CLI::App& app) {
  struct Args {
    std::string in, out = "perceived.mcap", topic = "/perception/cloud";
  };
  auto a = std::make_shared<Args>();
  CLI::App* p = app.add_subcommand("perceive",
                                   "Estimate the shelf planes, the object's primitive and pose, "
                                   "and contact candidates from a logged cloud");
  p->add_option("input", a->in,
                "MCAP log with a fused world-frame point cloud, or a .pcd/.ply file (metres)")
      ->required();
  p->add_option("--out,-o", a->out, "MCAP log to write the estimate to")->capture_default_str();
  p->add_option("--topic", a->topic, "the cloud's topic")->capture_default_str();
  p->callback([a] {
    if (a->in == a->out) throw CommandError("perceive: input and output must differ");
    run(a->in, a->out, a->topic);
  });
}

}  // namespace pivot::tools
