// The forward pass: per scene, sampling, grouping and every parameter-independent product; per
// parameter, the rest of SA1 and SA2 in row tiles with max-pooling fused into the last layer; per
// block of parameters, SA3 and the head.
#include "forward.hpp"

#include <algorithm>
#include <cmath>

#include "pivot/inference/sampling.hpp"

namespace pivot::inference::internal {

namespace {

int max_width(const std::vector<PackedLinear>& layers, int at_least) {
  int w = at_least;
  for (const PackedLinear& l : layers) w = std::max({w, l.in, l.out});
  return w;
}

std::size_t sz(int a, int b = 1, int c = 1) {
  return static_cast<std::size_t>(a) * static_cast<std::size_t>(b) * static_cast<std::size_t>(c);
}

// Runs `rows` rows of x (stride ldx) through `layers` (each with ReLU) on kernels k. With a group,
// the last layer max-pools into acc (stride ldacc) and nullptr is returned; without, the output of
// the last layer is returned (stride = its width). An empty chain pools x itself.
const float* run_chain(const Kernels& k, ThreadWorkspace& ws, const float* x, int rows, int ldx,
                       const std::vector<PackedLinear>& layers, float* buf_a, float* buf_b,
                       const int* group, float* acc, int ldacc, int x_width) {
  if (layers.empty()) {
    if (group != nullptr) k.max_pool(x, rows, x_width, ldx, group, acc, ldacc);
    return x;
  }
  float* bufs[2] = {buf_a, buf_b};
  for (std::size_t i = 0; i < layers.size(); ++i) {
    LinearArgs a;
    a.x = x;
    a.rows = rows;
    a.ldx = ldx;
    a.w = &layers[i];
    a.relu = true;
    a.bf16_scratch = ws.bf16.data();
    const bool last = i + 1 == layers.size();
    if (last && group != nullptr) {
      a.group = group;
      a.acc = acc;
      a.ldacc = ldacc;
      k.linear(a);
      return nullptr;
    }
    a.y = bufs[i % 2];
    a.ldy = layers[i].out;
    k.linear(a);
    x = a.y;
    ldx = a.ldy;
  }
  return x;
}

// y = W_point · v + b (+ ReLU) for `rows` point-column rows v (stride ldx) into y (stride out).
void point_part(const EngineData& e, ThreadWorkspace& ws, const SplitLayer& s, const float* v,
                int rows, int ldx, bool relu, float* y) {
  LinearArgs a;
  a.x = v;
  a.rows = rows;
  a.ldx = ldx;
  a.w = &s.point;
  a.relu = relu;
  a.y = y;
  a.ldy = s.out;
  (void)ws;
  // The point columns (small coordinate differences) stay fp32 on the bf16 paths too.
  e.kernels_fp32->linear(a);
}

}  // namespace

void allocate_scene(const ModelData& m, SceneData& s);

void allocate_buffers(EngineData& e) {
  const ModelData& m = e.model->data();
  const ModelConfig& c = m.config;
  const int n = c.n_object_points + c.n_env_points;
  const int m1 = c.sa1.centroids, m2 = c.sa2.centroids;
  const int w1 = c.sa1.mlp.back(), w2 = c.sa2.mlp.back(), w3 = c.sa3_mlp.back();
  const int tile_w = std::max(max_width(m.sa1, m.sa1_first.out), max_width(m.sa2, m.sa2_first.out));
  const int s3_w = max_width(m.sa3, m.sa3_first.out);
  int head_w = max_width(m.head, 1);
  if (m.has_dyn) head_w = std::max(head_w, 3);
  int max_rows = std::max({kTileRows, m1, kBlock * m2, kBlock});
  int max_in = std::max({tile_w, s3_w, head_w, m.sa2_first.w_feature.in, m.sa3_first.w_feature.in});
  e.ws.resize(e.options.threads);
  for (ThreadWorkspace& ws : e.ws) {
    ws.tile_in.resize(sz(kTileRows, tile_w));
    ws.tile_a.resize(std::max(sz(kTileRows, tile_w), sz(n)));  // also the FPS scratch
    ws.tile_b.resize(sz(kTileRows, tile_w));
    ws.uq.resize(m.sa1_first.out);
    ws.sa3_c_slots.resize(sz(kBlock, m2, m.sa3_first.out));
    ws.point_in.resize(4 * std::max({sz(c.sa1.centroids, c.sa1.neighbours),
                                     sz(c.sa2.centroids, c.sa2.neighbours), sz(kTileRows)}));
    ws.f1.resize(sz(m1, w1));
    ws.g2.resize(sz(m1, m.sa2_first.out));
    ws.f2.resize(sz(kBlock, m2, w2));
    ws.s3_a.resize(sz(kBlock, m2, s3_w));
    ws.s3_b.resize(sz(kBlock, m2, s3_w));
    ws.g3.resize(sz(kBlock, w3));
    ws.h_a.resize(sz(kBlock, head_w));
    ws.h_b.resize(sz(kBlock, head_w));
    ws.bf16.resize(is_bf16(e.isa) ? bf16_scratch_elems(max_rows, max_in) : 1);
  }
  allocate_scene(m, e.scene);
  for (ThreadWorkspace& ws : e.ws) allocate_scene(m, ws.scene);
}

void allocate_scene(const ModelData& m, SceneData& s) {
  const ModelConfig& c = m.config;
  const int n = c.n_object_points + c.n_env_points;
  const int m1 = c.sa1.centroids, k1 = c.sa1.neighbours, m2 = c.sa2.centroids,
            k2 = c.sa2.neighbours;
  const int w1 = c.sa1.mlp.back();
  s.xyz.resize(sz(n, 3));
  s.flag.resize(n);
  for (int i = 0; i < n; ++i) s.flag[i] = i < c.n_object_points ? 1.0f : 0.0f;
  s.c1.resize(m1);
  s.nb1.resize(sz(m1, k1));
  s.c2.resize(m2);
  s.nb2.resize(sz(m2, k2));
  s.xyz2.resize(sz(m1, 3));
  s.xyz3.resize(sz(m2, 3));
  s.obj_group.resize(sz(m1, k1));
  s.obj_rows_point.resize(sz(m1, k1));
  s.obj_p0.resize(sz(m1, k1, m.sa1_first.out));
  s.env_rows_point.resize(sz(m1, k1));
  s.env_group.resize(sz(m1, k1));
  s.env_max.resize(sz(m1, w1));
  s.rows2_point.resize(sz(m2, k2));
  s.rows2_group.resize(sz(m2, k2));
  s.rows2_d.resize(sz(m2, k2, m.sa2_first.out));
  s.sa3_c.resize(sz(m2, m.sa3_first.out));
  s.group3.resize(sz(kBlock, m2));
  for (int r = 0; r < kBlock * m2; ++r) s.group3[r] = r / m2;
}

void prepare_scene(const EngineData& e, SceneData& s, ThreadWorkspace& ws) {
  const ModelData& m = e.model->data();
  const ModelConfig& c = m.config;
  const int n = c.n_object_points + c.n_env_points;
  const int m1 = c.sa1.centroids, k1 = c.sa1.neighbours, m2 = c.sa2.centroids,
            k2 = c.sa2.neighbours;
  const int w1 = c.sa1.mlp.back();
  const float* xyz = s.xyz.data();

  // SA1 sampling and grouping over the scene points.
  farthest_point_sample(xyz, n, m1, s.c1.data(), ws.tile_a.data());
  ball_query(xyz, n, s.c1.data(), m1, c.sa1.radius, k1, s.nb1.data());
  for (int i = 0; i < m1; ++i) {
    for (int d = 0; d < 3; ++d) s.xyz2[sz(i, 3) + d] = xyz[sz(s.c1[i], 3) + d];
  }
  // SA2 sampling and grouping over the SA1 centroids.
  farthest_point_sample(s.xyz2.data(), m1, m2, s.c2.data(), ws.tile_a.data());
  ball_query(s.xyz2.data(), m1, s.c2.data(), m2, c.sa2.radius, k2, s.nb2.data());
  for (int i = 0; i < m2; ++i) {
    for (int d = 0; d < 3; ++d) s.xyz3[sz(i, 3) + d] = s.xyz2[sz(s.c2[i], 3) + d];
  }

  // SA1 rows: each centroid's distinct neighbours (ball query pads with repeats of the first,
  // which leave the max unchanged), split into object rows (need q) and environment rows.
  const SplitLayer& f1 = m.sa1_first;
  s.n_obj_rows = 0;
  int n_env_rows = 0;
  float* obj_in = ws.point_in.data();
  for (int i = 0; i < m1; ++i) {
    const int* row = s.nb1.data() + sz(i, k1);
    const float* p_c = xyz + sz(s.c1[i], 3);
    for (int j = 0; j < k1; ++j) {
      if (j > 0 && row[j] == row[0]) break;
      const int pt = row[j];
      if (s.flag[pt] != 0.0f) {
        const float* p = xyz + sz(pt, 3);
        float* v = obj_in + sz(s.n_obj_rows, 4);
        v[0] = p[0] - p_c[0];
        v[1] = p[1] - p_c[1];
        v[2] = p[2] - p_c[2];
        v[3] = s.flag[pt];
        s.obj_rows_point[s.n_obj_rows] = pt;
        s.obj_group[s.n_obj_rows++] = i;
      } else {
        s.env_rows_point[n_env_rows] = pt;
        s.env_group[n_env_rows++] = i;
      }
    }
  }
  s.n_env_rows = n_env_rows;
  point_part(e, ws, f1, obj_in, s.n_obj_rows, 4, false, s.obj_p0.data());
  if (c.contact_relative) {
    // The contact point relative to each object point: its point-only part, w_contact_t^T x_j.
    const float* wt = f1.w_contact_t.data();
    for (int r = 0; r < s.n_obj_rows; ++r) {
      const float* p = xyz + sz(s.obj_rows_point[r], 3);
      float* o = s.obj_p0.data() + sz(r, f1.out);
      for (int k = 0; k < 3; ++k) {
        const float* w = wt + sz(k, f1.out);
        for (int u = 0; u < f1.out; ++u) o[u] += w[u] * p[k];
      }
    }
  }
  // Environment rows through the whole SA1 MLP, pooled per centroid (post-ReLU values are >= 0,
  // so 0 is the identity of this max).
  std::fill(s.env_max.begin(), s.env_max.end(), 0.0f);
  for (int t0 = 0; t0 < n_env_rows; t0 += kTileRows) {
    const int rows = std::min(kTileRows, n_env_rows - t0);
    for (int r = 0; r < rows; ++r) {
      const int pt = s.env_rows_point[t0 + r];
      const float* p = xyz + sz(pt, 3);
      const float* p_c = xyz + sz(s.c1[s.env_group[t0 + r]], 3);
      float* v = ws.point_in.data() + sz(r, 4);
      v[0] = p[0] - p_c[0];
      v[1] = p[1] - p_c[1];
      v[2] = p[2] - p_c[2];
      v[3] = s.flag[pt];
    }
    point_part(e, ws, f1, ws.point_in.data(), rows, 4, true, ws.tile_in.data());
    run_chain(*e.kernels_fp32, ws, ws.tile_in.data(), rows, f1.out, m.sa1, ws.tile_a.data(),
              ws.tile_b.data(), s.env_group.data() + t0, s.env_max.data(), w1, f1.out);
  }

  // SA2 rows: distinct neighbours; the xyz columns and bias applied now.
  const SplitLayer& f2 = m.sa2_first;
  s.n_rows2 = 0;
  for (int i = 0; i < m2; ++i) {
    const int* row = s.nb2.data() + sz(i, k2);
    const float* p_c = s.xyz2.data() + sz(s.c2[i], 3);
    for (int j = 0; j < k2; ++j) {
      if (j > 0 && row[j] == row[0]) break;
      const float* p = s.xyz2.data() + sz(row[j], 3);
      float* v = ws.point_in.data() + sz(s.n_rows2, 3);
      v[0] = p[0] - p_c[0];
      v[1] = p[1] - p_c[1];
      v[2] = p[2] - p_c[2];
      s.rows2_point[s.n_rows2] = row[j];
      s.rows2_group[s.n_rows2++] = i;
    }
  }
  point_part(e, ws, f2, ws.point_in.data(), s.n_rows2, 3, false, s.rows2_d.data());
  // SA3: absolute xyz columns and bias per SA2 centroid.
  point_part(e, ws, m.sa3_first, s.xyz3.data(), m2, 3, false, s.sa3_c.data());
  s.valid = true;
}

namespace {

// SA1 and SA2 of one parameter q against scene s, max-pooled into ws.f2's slot.
void sa12(const EngineData& e, const SceneData& s, ThreadWorkspace& ws, const float* q, int slot) {
  const ModelData& m = e.model->data();
  const ModelConfig& c = m.config;
  const int m1 = c.sa1.centroids, m2 = c.sa2.centroids;
  const int w1 = c.sa1.mlp.back(), w2 = c.sa2.mlp.back();
  const SplitLayer& f1 = m.sa1_first;
  const SplitLayer& f2 = m.sa2_first;
  const int pd = c.param_dim;
  // SA1 object rows: h0 = relu(point part + W_q q), then the rest of the MLP, pooled into f1
  // which starts from the environment rows' pooled maximum.
  for (int o = 0; o < f1.out; ++o) {
    float acc = 0.0f;
    for (int k = 0; k < pd; ++k) acc += f1.w_param[sz(o, pd) + k] * q[k];
    ws.uq[o] = acc;
  }
  std::copy(s.env_max.begin(), s.env_max.end(), ws.f1.begin());
  for (int t0 = 0; t0 < s.n_obj_rows; t0 += kTileRows) {
    const int rows = std::min(kTileRows, s.n_obj_rows - t0);
    for (int r = 0; r < rows; ++r) {
      const float* p0 = s.obj_p0.data() + sz(t0 + r, f1.out);
      e.kernels->add_relu(p0, ws.uq.data(), ws.tile_in.data() + sz(r, f1.out), f1.out);
    }
    run_chain(*e.kernels_fp32, ws, ws.tile_in.data(), rows, f1.out, m.sa1, ws.tile_a.data(),
              ws.tile_b.data(), s.obj_group.data() + t0, ws.f1.data(), w1, f1.out);
  }
  // SA2: the feature columns of the first layer once per SA1 centroid (G = W_f f1), then per row
  // h0 = relu(G[j] + W_xyz (x_j - x_c) + b), the rest of the MLP pooled into f2.
  LinearArgs g;
  g.x = ws.f1.data();
  g.rows = m1;
  g.ldx = w1;
  g.w = &f2.w_feature;
  g.relu = false;
  g.y = ws.g2.data();
  g.ldy = f2.out;
  g.bf16_scratch = ws.bf16.data();
  e.kernels->linear(g);
  float* f2_slot = ws.f2.data() + sz(slot, m2, w2);
  for (int t0 = 0; t0 < s.n_rows2; t0 += kTileRows) {
    const int rows = std::min(kTileRows, s.n_rows2 - t0);
    for (int r = 0; r < rows; ++r) {
      const float* d = s.rows2_d.data() + sz(t0 + r, f2.out);
      const float* gj = ws.g2.data() + sz(s.rows2_point[t0 + r], f2.out);
      e.kernels->add_relu(gj, d, ws.tile_in.data() + sz(r, f2.out), f2.out);
    }
    run_chain(*e.kernels, ws, ws.tile_in.data(), rows, f2.out, m.sa2, ws.tile_a.data(),
              ws.tile_b.data(), s.rows2_group.data() + t0, f2_slot, w2, f2.out);
  }
}

// SA3 and the head for the nb parameters whose SA2 features are in ws.f2, writing outputs b0...
// sa3_c: the scene's W_xyz x_c + b per SA2 centroid, shared by all slots or (per_slot) one block
// of centroids per slot.
void sa3_head(const EngineData& e, ThreadWorkspace& ws, const float* sa3_c, bool per_slot, int nb,
              const ScoreCall& call, int b0) {
  const ModelData& m = e.model->data();
  const ModelConfig& c = m.config;
  const int m2 = c.sa2.centroids;
  const int w2 = c.sa2.mlp.back(), w3 = c.sa3_mlp.back();
  const SplitLayer& f3 = m.sa3_first;
  // Feature columns as one product, + (W_xyz x_c + b), ReLU, the rest of the MLP max-pooled per
  // parameter slot.
  const int rows3 = nb * m2;
  LinearArgs g;
  g.x = ws.f2.data();
  g.rows = rows3;
  g.ldx = w2;
  g.w = &f3.w_feature;
  g.relu = false;
  g.y = ws.s3_a.data();
  g.ldy = f3.out;
  g.bf16_scratch = ws.bf16.data();
  e.kernels->linear(g);
  for (int r = 0; r < rows3; ++r) {
    float* h = ws.s3_a.data() + sz(r, f3.out);
    const float* cx = sa3_c + sz(per_slot ? r : r % m2, f3.out);
    e.kernels->add_relu(h, cx, h, f3.out);
  }
  std::fill(ws.g3.begin(), ws.g3.begin() + sz(nb, w3), 0.0f);
  const SceneData& s0 = e.scene;  // group3 (row -> slot) is the same in every scene buffer
  run_chain(*e.kernels, ws, ws.s3_a.data(), rows3, f3.out, m.sa3, ws.s3_b.data(), ws.s3_a.data(),
            s0.group3.data(), ws.g3.data(), w3, f3.out);
  // Head: hidden layers with ReLU, then the logit (and the dynamics) without.
  const float* x = ws.g3.data();
  int ldx = w3;
  float* bufs[2] = {ws.h_a.data(), ws.h_b.data()};
  for (std::size_t i = 0; i < m.head.size(); ++i) {
    LinearArgs a;
    a.x = x;
    a.rows = nb;
    a.ldx = ldx;
    a.w = &m.head[i];
    a.relu = i + 1 < m.head.size();
    a.y = bufs[i % 2];
    a.ldy = m.head[i].out;
    a.bf16_scratch = ws.bf16.data();
    if (i + 1 == m.head.size() && m.has_dyn && call.dynamics != nullptr) {
      LinearArgs d = a;
      d.w = &m.dyn;
      d.relu = false;
      d.y = call.dynamics + sz(b0, 3);
      d.ldy = 3;
      e.kernels->linear(d);
    }
    e.kernels->linear(a);
    x = a.y;
    ldx = a.ldy;
  }
  for (int i = 0; i < nb; ++i) {
    const float logit = x[sz(i, ldx)];
    call.probabilities[b0 + i] = 1.0f / (1.0f + std::exp(-logit));
    if (call.logits != nullptr) call.logits[b0 + i] = logit;
  }
}

}  // namespace

void score_range(const EngineData& e, const SceneData& s, ThreadWorkspace& ws,
                 const ScoreCall& call, int begin, int end) {
  const ModelConfig& c = e.model->config();
  const std::size_t f2_block = sz(c.sa2.centroids, c.sa2.mlp.back());
  for (int b0 = begin; b0 < end; b0 += kBlock) {
    const int nb = std::min(kBlock, end - b0);
    std::fill(ws.f2.begin(), ws.f2.begin() + nb * f2_block, 0.0f);
    for (int slot = 0; slot < nb; ++slot) {
      sa12(e, s, ws, call.params + sz(b0 + slot, c.param_dim), slot);
    }
    sa3_head(e, ws, s.sa3_c.data(), false, nb, call, b0);
  }
}

void score_samples_range(const EngineData& e, ThreadWorkspace& ws, const ScoreCall& call,
                         const float* object_xyz, const float* env_xyz, int begin, int end) {
  const ModelConfig& c = e.model->config();
  const int n_obj = c.n_object_points, n_env = c.n_env_points;
  const std::size_t f2_block = sz(c.sa2.centroids, c.sa2.mlp.back());
  const std::size_t c_block = sz(c.sa2.centroids, e.model->data().sa3_first.out);
  SceneData& s = ws.scene;
  for (int b0 = begin; b0 < end; b0 += kBlock) {
    const int nb = std::min(kBlock, end - b0);
    std::fill(ws.f2.begin(), ws.f2.begin() + nb * f2_block, 0.0f);
    for (int slot = 0; slot < nb; ++slot) {
      const int i = b0 + slot;
      const float* obj = object_xyz + sz(i, n_obj, 3);
      const float* env = env_xyz + sz(i, n_env, 3);
      std::copy(obj, obj + 3 * n_obj, s.xyz.begin());
      std::copy(env, env + 3 * n_env, s.xyz.begin() + 3 * n_obj);
      prepare_scene(e, s, ws);
      sa12(e, s, ws, call.params + sz(i, c.param_dim), slot);
      std::copy(s.sa3_c.begin(), s.sa3_c.begin() + c_block,
                ws.sa3_c_slots.begin() + slot * c_block);
    }
    sa3_head(e, ws, ws.sa3_c_slots.data(), true, nb, call, b0);
  }
}

}  // namespace pivot::inference::internal
