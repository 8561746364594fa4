#include "pivot/train/prepare.hpp"

#include <algorithm>
#include <cassert>
#include <numeric>

#include "pivot/inference/sampling.hpp"

namespace pivot::train {

namespace {

// Writes `count` points chosen from `src` (n × 3) into dst (count × 3), as prepare_input says.
void choose_points(const std::vector<float>& src, int count, std::mt19937_64& rng,
                   std::vector<int>& order, float* dst) {
  const int n = static_cast<int>(src.size() / 3);
  assert(n >= 1);
  order.resize(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  // Partial Fisher-Yates: the first min(n, count) entries become a uniform random subset.
  const int take = std::min(n, count);
  for (int i = 0; i < take; ++i) {
    const int j = std::uniform_int_distribution<int>(i, n - 1)(rng);
    std::swap(order[i], order[j]);
  }
  for (int i = 0; i < count; ++i) {
    const int k = i < take ? order[i] : order[std::uniform_int_distribution<int>(0, n - 1)(rng)];
    std::copy_n(&src[3 * static_cast<std::size_t>(k)], 3, dst + 3 * i);
  }
}

}  // namespace

void prepare_input(const Sample& sample, const inference::ModelConfig& config, std::mt19937_64& rng,
                   NetInput& out) {
  const int n_obj = config.n_object_points, n_env = config.n_env_points;
  out.xyz.resize(3 * static_cast<std::size_t>(n_obj + n_env));
  std::vector<int> order;
  choose_points(sample.object_xyz, n_obj, rng, order, out.xyz.data());
  choose_points(sample.env_xyz, n_env, rng, order, out.xyz.data() + 3 * n_obj);
  // Scene frame: origin at the centroid of the chosen object points (summed in double).
  double c[3] = {0, 0, 0};
  for (int i = 0; i < n_obj; ++i)
    for (int k = 0; k < 3; ++k) c[k] += out.xyz[3 * i + k];
  for (int k = 0; k < 3; ++k) c[k] /= n_obj;
  for (int i = 0; i < n_obj + n_env; ++i)
    for (int k = 0; k < 3; ++k) out.xyz[3 * i + k] -= static_cast<float>(c[k]);
  out.q = sample.param;
  out.label = sample.label;
  out.has_reached_delta = sample.has_reached_delta;
  out.reached_delta = sample.reached_delta;
  group_points(config, out);
}

void group_points(const inference::ModelConfig& config, NetInput& in) {
  const int n = static_cast<int>(in.xyz.size() / 3);
  const int m1 = config.sa1.centroids, k1 = config.sa1.neighbours;
  const int m2 = config.sa2.centroids, k2 = config.sa2.neighbours;
  assert(m1 <= n && m2 <= m1);
  in.sa1_centroids.resize(static_cast<std::size_t>(m1));
  in.sa1_groups.resize(static_cast<std::size_t>(m1) * k1);
  in.sa2_centroids.resize(static_cast<std::size_t>(m2));
  in.sa2_groups.resize(static_cast<std::size_t>(m2) * k2);
  in.sa1_xyz.resize(3 * static_cast<std::size_t>(m1));
  inference::farthest_point_sample(in.xyz.data(), n, m1, in.sa1_centroids.data());
  inference::ball_query(in.xyz.data(), n, in.sa1_centroids.data(), m1, config.sa1.radius, k1,
                        in.sa1_groups.data());
  for (int i = 0; i < m1; ++i)
    std::copy_n(&in.xyz[3 * static_cast<std::size_t>(in.sa1_centroids[i])], 3, &in.sa1_xyz[3 * i]);
  inference::farthest_point_sample(in.sa1_xyz.data(), m1, m2, in.sa2_centroids.data());
  inference::ball_query(in.sa1_xyz.data(), m1, in.sa2_centroids.data(), m2, config.sa2.radius, k2,
                        in.sa2_groups.data());
}

}  // namespace pivot::train
