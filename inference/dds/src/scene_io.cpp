// Random and JSON scenes for the command line, tests and benchmark.
#include "pivot/dds/scene_io.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

namespace pivot::dds {

SceneQuery random_scene(const inference::ModelConfig& c, int n_params, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  SceneQuery q;
  // Object: a 6 cm box's volume around the origin (the scene frame's origin is its centroid).
  for (int i = 0; i < c.n_object_points; ++i)
    for (int k = 0; k < 3; ++k) q.object_xyz.push_back(0.03f * u(rng));
  // Environment: the shelf board at z = -3 cm and a back wall at y = +8 cm.
  for (int i = 0; i < c.n_env_points; ++i) {
    if (i % 2 == 0) {
      q.env_xyz.insert(q.env_xyz.end(), {0.15f * u(rng), 0.08f * u(rng), -0.03f});
    } else {
      q.env_xyz.insert(q.env_xyz.end(), {0.15f * u(rng), 0.08f, 0.1f * u(rng) + 0.05f});
    }
  }
  // Parameters: translation, rotation about z (first two columns), a contact point on the box.
  for (int p = 0; p < n_params; ++p) {
    const float yaw = 0.5f * u(rng);
    float v[12] = {0.05f * u(rng), 0.05f * u(rng), 0.01f * u(rng),
                   std::cos(yaw),  std::sin(yaw),  0,
                   -std::sin(yaw), std::cos(yaw),  0,
                   0.03f * u(rng), -0.03f,         0.03f * u(rng)};
    for (int k = 0; k < c.param_dim; ++k) q.params.push_back(k < 12 ? v[k] : 0.1f * u(rng));
  }
  return q;
}

namespace {

logs::Status read_points(const nlohmann::json& j, const std::string& field, std::size_t width,
                         std::vector<float>* out) {
  if (!j.contains(field) || !j[field].is_array())
    return logs::Status::error("missing array '" + field + "'");
  std::size_t i = 0;
  for (const auto& row : j[field]) {
    if (!row.is_array() || row.size() != width)
      return logs::Status::error(field + "[" + std::to_string(i) + "] has " +
                                 std::to_string(row.is_array() ? row.size() : 0) +
                                 " values, want " + std::to_string(width));
    for (const auto& v : row) {
      if (!v.is_number())
        return logs::Status::error(field + "[" + std::to_string(i) + "] holds a non-number");
      out->push_back(v.get<float>());
    }
    ++i;
  }
  return logs::Status::ok();
}

}  // namespace

logs::Status load_scene_json(const std::string& path, SceneQuery* out) {
  std::ifstream in(path);
  if (!in) return logs::Status::error(path + ": cannot open");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    return logs::Status::error(path + ": bad JSON: " + e.what());
  }
  SceneQuery q;
  logs::Status st = read_points(j, "object_xyz", 3, &q.object_xyz);
  if (st.is_ok()) st = read_points(j, "env_xyz", 3, &q.env_xyz);
  if (st.is_ok() && j.contains("params") && j["params"].is_array() && !j["params"].empty())
    st = read_points(j, "params", j["params"][0].is_array() ? j["params"][0].size() : 0, &q.params);
  if (!st.is_ok()) return st.with_context(path);
  *out = std::move(q);
  return logs::Status::ok();
}

}  // namespace pivot::dds
