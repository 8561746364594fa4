#include "pivot/train/synthetic.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <stdexcept>

namespace pivot::train {

namespace {

constexpr float kWallY = 0.30f;
constexpr float kBaseSize[3] = {0.10f, 0.08f, 0.14f};
constexpr float kNormals[5][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};

struct Box {
  float centre[3];
  float half[3];
  float wall_gap;  // wall y minus the back face's y
};

float uniform(std::mt19937_64& rng, float lo, float hi) {
  return std::uniform_real_distribution<float>(lo, hi)(rng);
}

// A point on face f of the box, relative to the centre, inset by `inset` of the half sizes.
void point_on_face(std::mt19937_64& rng, const Box& b, int f, float inset, float* p) {
  const int axis = f < 2 ? 0 : f < 4 ? 1 : 2;
  for (int k = 0; k < 3; ++k) p[k] = uniform(rng, -inset, inset) * b.half[k];
  p[axis] = kNormals[f][axis] * b.half[axis];
}

Box draw_box(std::mt19937_64& rng, float scale[3]) {
  Box b{};
  for (int k = 0; k < 3; ++k) {
    scale[k] = uniform(rng, 0.6f, 1.3f);
    b.half[k] = 0.5f * kBaseSize[k] * scale[k];
  }
  b.wall_gap = uniform(rng, 0.005f, 0.12f);
  b.centre[0] = uniform(rng, -0.1f, 0.1f);
  b.centre[1] = kWallY - b.wall_gap - b.half[1];
  b.centre[2] = b.half[2];
  return b;
}

// Area-weighted noisy points on the five visible faces (world frame).
void object_points(std::mt19937_64& rng, const Box& b, int n, std::vector<float>& out) {
  float area[5];
  for (int f = 0; f < 5; ++f) {
    const int axis = f < 2 ? 0 : f < 4 ? 1 : 2;
    area[f] = 4.0f * b.half[(axis + 1) % 3] * b.half[(axis + 2) % 3];
  }
  std::discrete_distribution<int> face(area, area + 5);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  out.resize(3 * static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    float p[3];
    point_on_face(rng, b, face(rng), 1.0f, p);
    for (int k = 0; k < 3; ++k) out[3 * i + k] = b.centre[k] + p[k] + noise(rng);
  }
}

// Floor (outside the box's footprint) and back-wall points around the box (world frame).
void env_points(std::mt19937_64& rng, const Box& b, int n, std::vector<float>& out) {
  std::normal_distribution<float> noise(0.0f, 0.001f);
  out.resize(3 * static_cast<std::size_t>(n));
  const float x0 = b.centre[0] - 0.3f, x1 = b.centre[0] + 0.3f;
  for (int i = 0; i < n;) {
    float p[3];
    if (uniform(rng, 0.0f, 1.0f) < 0.5f) {
      p[0] = uniform(rng, x0, x1);
      p[1] = uniform(rng, kWallY - 0.45f, kWallY);
      p[2] = 0.0f;
      if (std::fabs(p[0] - b.centre[0]) < b.half[0] && std::fabs(p[1] - b.centre[1]) < b.half[1])
        continue;
    } else {
      p[0] = uniform(rng, x0, x1);
      p[1] = kWallY;
      p[2] = uniform(rng, 0.0f, 0.3f);
    }
    for (int k = 0; k < 3; ++k) out[3 * i + k] = p[k] + noise(rng);
    ++i;
  }
}

// One parameter with its contact face, redrawn until it is clear of both rule boundaries.
void draw_parameter(std::mt19937_64& rng, const Box& b, std::array<float, 12>& q, int& face) {
  for (;;) {
    const float phi = uniform(rng, 0.0f, 2.0f * static_cast<float>(M_PI));
    const float u[3] = {std::cos(phi), std::sin(phi), 0.0f};
    const float s = uniform(rng, 0.02f, 0.12f);
    if (uniform(rng, 0.0f, 1.0f) < 0.5f) {
      face = 0;
      for (int f = 1; f < 4; ++f) {
        if (kNormals[f][0] * u[0] + kNormals[f][1] * u[1] <
            kNormals[face][0] * u[0] + kNormals[face][1] * u[1])
          face = f;
      }
    } else {
      face = std::uniform_int_distribution<int>(0, 4)(rng);
    }
    const float nu = kNormals[face][0] * u[0] + kNormals[face][1] * u[1];
    const float wall = s * u[1] - b.wall_gap;
    if (std::fabs(nu + 0.5f) < 0.1f || std::fabs(wall) < 0.01f) continue;
    const float yaw = uniform(rng, -0.3f, 0.3f);
    q[0] = s * u[0];
    q[1] = s * u[1];
    q[2] = 0.0f;
    // First two columns of Rz(yaw), column-major.
    q[3] = std::cos(yaw), q[4] = std::sin(yaw), q[5] = 0.0f;
    q[6] = -std::sin(yaw), q[7] = std::cos(yaw), q[8] = 0.0f;
    point_on_face(rng, b, face, 0.8f, &q[9]);
    return;
  }
}

}  // namespace

int synthetic_rule(const std::array<float, 12>& q, int contact_face, float wall_gap) {
  const float s = std::hypot(q[0], q[1]);
  if (contact_face < 0 || contact_face > 4 || s <= 0.0f) return 0;
  const float nu = (kNormals[contact_face][0] * q[0] + kNormals[contact_face][1] * q[1]) / s;
  return nu <= -0.5f && q[1] <= wall_gap ? 1 : 0;
}

std::vector<Sample> make_synthetic_samples(const SyntheticOptions& o) {
  if (o.scenes < 1 || o.params_per_scene < 1 || o.object_points < 1 || o.env_points < 1)
    throw std::invalid_argument(
        "synthetic dataset: scenes, params per scene and point counts "
        "must be at least 1");
  if (!(o.label_noise >= 0.0f && o.label_noise < 0.5f))
    throw std::invalid_argument("synthetic dataset: label noise " + std::to_string(o.label_noise) +
                                " is outside [0, 0.5)");
  std::vector<Sample> out;
  out.reserve(static_cast<std::size_t>(o.scenes) * o.params_per_scene);
  for (int scene = 0; scene < o.scenes; ++scene) {
    // One stream per scene, so a scene does not depend on how many came before it.
    std::mt19937_64 rng(o.seed * 1000003ull + static_cast<std::uint64_t>(scene));
    Sample base;
    base.scene_id = static_cast<std::uint64_t>(scene);
    base.object_name = "box";
    float scale[3];
    const Box box = draw_box(rng, scale);
    for (int k = 0; k < 3; ++k) base.object_scale[k] = scale[k];
    object_points(rng, box, o.object_points, base.object_xyz);
    env_points(rng, box, o.env_points, base.env_xyz);
    // The contract's contact point is relative to the object points' centroid, not the box's
    // centre (the points are spread over the faces unevenly and carry noise).
    float shift[3] = {0.0f, 0.0f, 0.0f};
    for (int j = 0; j < o.object_points; ++j)
      for (int k = 0; k < 3; ++k) shift[k] += base.object_xyz[3 * j + k];
    for (int k = 0; k < 3; ++k) shift[k] = box.centre[k] - shift[k] / o.object_points;
    for (int i = 0; i < o.params_per_scene; ++i) {
      Sample s = base;
      int face = 0;
      draw_parameter(rng, box, s.param, face);
      for (int k = 0; k < 3; ++k) s.param[9 + k] += shift[k];
      s.label = synthetic_rule(s.param, face, box.wall_gap);
      if (uniform(rng, 0.0f, 1.0f) < o.label_noise) s.label = 1 - s.label;
      out.push_back(std::move(s));
    }
  }
  return out;
}

Status write_synthetic_dataset(const std::string& dir, const SyntheticOptions& options, int shards,
                               std::vector<std::string>& paths) {
  if (shards < 1 || shards > options.scenes)
    return Status::error("shard count " + std::to_string(shards) + " must be in [1, scenes]");
  std::vector<Sample> samples;
  try {
    samples = make_synthetic_samples(options);
  } catch (const std::invalid_argument& e) {
    return Status::error(e.what());
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::error("cannot create " + dir + ": " + ec.message());
  const std::size_t per_scene = static_cast<std::size_t>(options.params_per_scene);
  for (int k = 0; k < shards; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "shard-%03d.mcap", k);
    const std::string path = (std::filesystem::path(dir) / name).string();
    const std::size_t first = per_scene * (static_cast<std::size_t>(options.scenes) * k / shards);
    const std::size_t last =
        per_scene * (static_cast<std::size_t>(options.scenes) * (k + 1) / shards);
    ShardWriter writer;
    PIVOT_RETURN_IF_ERROR(writer.open(path));
    for (std::size_t i = first; i < last; ++i) PIVOT_RETURN_IF_ERROR(writer.write(samples[i]));
    PIVOT_RETURN_IF_ERROR(writer.close());
    paths.push_back(path);
  }
  return Status::ok();
}

}  // namespace pivot::train
