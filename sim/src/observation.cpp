// Shared pieces of a capture's preparation for the model (observation_internal.hpp).
#include <algorithm>
#include <random>

#include "observation_internal.hpp"
#include "pivot/sim/skill_robot.hpp"

namespace pivot::sim::internal {

std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t use, std::uint64_t index) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + use * 0xBF58476D1CE4E5B9ull + index;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

void truth_indices(const PointCloud& fused, std::vector<int>& object, std::vector<int>& env) {
  object.clear();
  env.clear();
  for (std::size_t i = 0; i < fused.size(); ++i) {
    const Label l = fused.labels[i];
    if (l == Label::kObject) object.push_back(static_cast<int>(i));
    if (l == Label::kShelfBottom || l == Label::kShelfWall) env.push_back(static_cast<int>(i));
  }
}

void keep_points(const std::vector<Eigen::Vector3f>& points, std::vector<int> indices, int keep,
                 std::uint64_t seed, std::vector<float>& out) {
  if (keep > 0 && indices.size() > static_cast<std::size_t>(keep)) {
    std::mt19937_64 rng(seed);
    for (int i = 0; i < keep; ++i) {
      const int j =
          std::uniform_int_distribution<int>(i, static_cast<int>(indices.size()) - 1)(rng);
      std::swap(indices[i], indices[j]);
    }
    indices.resize(static_cast<std::size_t>(keep));
    std::sort(indices.begin(), indices.end());
  }
  out.clear();
  out.reserve(3 * indices.size());
  for (int i : indices) out.insert(out.end(), points[i].data(), points[i].data() + 3);
}

std::string observe_for_model(const Scene& scene, const SceneCapture& capture, bool truth,
                              int object_points, int env_points, std::uint64_t seed,
                              ModelObservation& out, bool one_object) {
  std::vector<int> object_indices, env_indices;
  if (truth) {
    out.object = true_primitive(scene.objects[0]);
    out.planes = shelf_planes(scene.shelf);
    truth_indices(capture.fused, object_indices, env_indices);
  } else {
    PerceptionResult r;
    PerceptionOptions options;
    options.merge_object_clusters = one_object;
    if (const Status s = perceive(capture.fused.positions, options, r); !s.is_ok())
      return "perception: " + s.message();
    out.object = r.object;
    out.planes = r.planes;
    object_indices = r.object_indices;
    env_indices = r.environment_indices;
    out.perceived = true;
    out.perception = std::move(r);
  }
  if (object_indices.empty() || env_indices.empty()) return "no object or no environment points";
  keep_points(capture.fused.positions, object_indices, object_points, mix_seed(seed, 1, 0),
              out.object_xyz);
  keep_points(capture.fused.positions, env_indices, env_points, mix_seed(seed, 2, 0), out.env_xyz);
  return {};
}

}  // namespace pivot::sim::internal
