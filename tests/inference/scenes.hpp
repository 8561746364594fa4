// Test helpers: seeded random scenes and parameters, and a literal, unoptimised forward pass of the
// contract (docs/inference.md) written independently of the engine, as the truth the engine's
// paths are checked against.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "pivot/inference/weights.hpp"

namespace pivot::inference::testing {

// A scene in the scene frame: the object a jittered box of ~10 cm around the origin; the
// environment a shelf floor and back wall around it.
struct TestScene {
  std::vector<float> object_xyz, env_xyz;
};

inline TestScene random_scene(int n_object, int n_env, std::uint64_t seed) {
  std::mt19937 rng(static_cast<std::uint32_t>(seed));
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  TestScene s;
  for (int i = 0; i < n_object; ++i) {
    s.object_xyz.insert(s.object_xyz.end(), {0.05f * u(rng), 0.04f * u(rng), 0.06f * u(rng)});
  }
  for (int i = 0; i < n_env; ++i) {
    if (i % 2 == 0) {  // floor at z = -0.06
      s.env_xyz.insert(s.env_xyz.end(), {0.3f * u(rng), 0.2f * u(rng), -0.06f});
    } else {  // back wall at y = 0.15
      s.env_xyz.insert(s.env_xyz.end(), {0.3f * u(rng), 0.15f, 0.15f * u(rng) + 0.09f});
    }
  }
  return s;
}

inline std::vector<float> random_params(int n, int dim, std::uint64_t seed) {
  std::mt19937 rng(static_cast<std::uint32_t>(seed));
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> q(static_cast<std::size_t>(n) * dim);
  for (float& v : q) v = 0.1f * u(rng);
  return q;
}

// ---- The literal forward pass ------------------------------------------------------------------

inline float sq_dist(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

// FPS written from the definition: at each step, for every point, its distance to the nearest
// chosen sample (recomputed from scratch), the first point attaining the largest such distance.
inline std::vector<int> naive_fps(const std::vector<float>& xyz, int m) {
  const int n = static_cast<int>(xyz.size() / 3);
  std::vector<int> chosen{0};
  while (static_cast<int>(chosen.size()) < m) {
    int best = -1;
    float best_d = -1.0f;
    for (int i = 0; i < n; ++i) {
      float nearest = INFINITY;
      for (int c : chosen) nearest = std::min(nearest, sq_dist(&xyz[3 * i], &xyz[3 * c]));
      if (nearest > best_d) {
        best_d = nearest;
        best = i;
      }
    }
    chosen.push_back(best);
  }
  return chosen;
}

// Ball query from the definition: all points within the radius, in index order, the first k,
// padded with the first.
inline std::vector<int> naive_ball(const std::vector<float>& xyz, const std::vector<int>& centres,
                                   float radius, int k) {
  const int n = static_cast<int>(xyz.size() / 3);
  std::vector<int> out;
  for (int c : centres) {
    std::vector<int> inside;
    for (int j = 0; j < n; ++j) {
      if (sq_dist(&xyz[3 * j], &xyz[3 * c]) <= radius * radius) inside.push_back(j);
    }
    inside.resize(std::min<std::size_t>(inside.size(), k));
    while (static_cast<int>(inside.size()) < k) inside.push_back(inside.front());
    out.insert(out.end(), inside.begin(), inside.end());
  }
  return out;
}

// y = W x + b (double accumulation), ReLU optional.
inline std::vector<double> naive_linear(const WeightFile& w, const std::string& name,
                                        const std::vector<double>& x, bool relu) {
  const Tensor& W = *w.find(name + ".weight");
  const Tensor& b = *w.find(name + ".bias");
  const std::size_t out = W.shape[0], in = W.shape[1];
  std::vector<double> y(out);
  for (std::size_t o = 0; o < out; ++o) {
    double s = b.data[o];
    for (std::size_t k = 0; k < in; ++k) s += static_cast<double>(W.data[o * in + k]) * x[k];
    y[o] = relu ? std::max(s, 0.0) : s;
  }
  return y;
}

inline std::vector<double> naive_mlp(const WeightFile& w, const std::string& prefix, int layers,
                                     std::vector<double> x) {
  for (int i = 0; i < layers; ++i) x = naive_linear(w, prefix + "." + std::to_string(i), x, true);
  return x;
}

struct NaiveResult {
  std::vector<double> logit;     // per parameter
  std::vector<double> dynamics;  // per parameter × 3 (when the model has it)
};

// The contract's network, literally: full 16-wide SA1 inputs, every neighbour slot (repeats
// included), double accumulation.
inline NaiveResult naive_forward(const WeightFile& w, const TestScene& scene,
                                 const std::vector<float>& params, int n_params) {
  const ModelConfig& c = w.config;
  std::vector<float> xyz = scene.object_xyz;
  xyz.insert(xyz.end(), scene.env_xyz.begin(), scene.env_xyz.end());
  const int n_obj = c.n_object_points;
  const std::vector<int> c1 = naive_fps(xyz, c.sa1.centroids);
  const std::vector<int> nb1 = naive_ball(xyz, c1, c.sa1.radius, c.sa1.neighbours);
  std::vector<float> xyz2;
  for (int i : c1) xyz2.insert(xyz2.end(), &xyz[3 * i], &xyz[3 * i] + 3);
  const std::vector<int> c2 = naive_fps(xyz2, c.sa2.centroids);
  const std::vector<int> nb2 = naive_ball(xyz2, c2, c.sa2.radius, c.sa2.neighbours);
  NaiveResult res;
  for (int p = 0; p < n_params; ++p) {
    const float* q = &params[static_cast<std::size_t>(p) * c.param_dim];
    std::vector<std::vector<double>> f1(c.sa1.centroids);
    for (int i = 0; i < c.sa1.centroids; ++i) {
      for (int j = 0; j < c.sa1.neighbours; ++j) {
        const int pt = nb1[static_cast<std::size_t>(i) * c.sa1.neighbours + j];
        const bool is_obj = pt < n_obj;
        std::vector<double> in;
        for (int d = 0; d < 3; ++d) in.push_back(xyz[3 * pt + d] - xyz[3 * c1[i] + d]);
        in.push_back(is_obj ? 1.0 : 0.0);
        for (int k = 0; k < c.param_dim; ++k) in.push_back(is_obj ? q[k] : 0.0);
        std::vector<double> h = naive_mlp(w, "sa1", static_cast<int>(c.sa1.mlp.size()), in);
        if (j == 0) f1[i] = h;
        for (std::size_t o = 0; o < h.size(); ++o) f1[i][o] = std::max(f1[i][o], h[o]);
      }
    }
    std::vector<std::vector<double>> f2(c.sa2.centroids);
    for (int i = 0; i < c.sa2.centroids; ++i) {
      for (int j = 0; j < c.sa2.neighbours; ++j) {
        const int pt = nb2[static_cast<std::size_t>(i) * c.sa2.neighbours + j];
        std::vector<double> in;
        for (int d = 0; d < 3; ++d) in.push_back(xyz2[3 * pt + d] - xyz2[3 * c2[i] + d]);
        in.insert(in.end(), f1[pt].begin(), f1[pt].end());
        std::vector<double> h = naive_mlp(w, "sa2", static_cast<int>(c.sa2.mlp.size()), in);
        if (j == 0) f2[i] = h;
        for (std::size_t o = 0; o < h.size(); ++o) f2[i][o] = std::max(f2[i][o], h[o]);
      }
    }
    std::vector<double> g;
    for (int i = 0; i < c.sa2.centroids; ++i) {
      std::vector<double> in;
      for (int d = 0; d < 3; ++d) in.push_back(xyz2[3 * c2[i] + d]);
      in.insert(in.end(), f2[i].begin(), f2[i].end());
      std::vector<double> h = naive_mlp(w, "sa3", static_cast<int>(c.sa3_mlp.size()), in);
      if (i == 0) g = h;
      for (std::size_t o = 0; o < h.size(); ++o) g[o] = std::max(g[o], h[o]);
    }
    std::vector<double> h = naive_mlp(w, "head", static_cast<int>(c.head.size()), g);
    res.logit.push_back(naive_linear(w, "head." + std::to_string(c.head.size()), h, false)[0]);
    if (c.dynamics_head) {
      const std::vector<double> d = naive_linear(w, "dyn.0", h, false);
      res.dynamics.insert(res.dynamics.end(), d.begin(), d.end());
    }
  }
  return res;
}

// A small config for the literal comparison (the literal pass is slow).
inline ModelConfig small_config() {
  ModelConfig c;
  c.n_object_points = 48;
  c.n_env_points = 40;
  c.sa1 = {24, 0.05f, 8, {16, 24, 32}};
  c.sa2 = {8, 0.12f, 6, {32, 40}};
  c.sa3_mlp = {48, 64};
  c.head = {32, 16};
  return c;
}

}  // namespace pivot::inference::testing
