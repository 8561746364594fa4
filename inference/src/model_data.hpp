// Internal layout of Model and Engine: the split first layers, packed layers, and the workspaces.
#pragma once

#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "kernels.hpp"
#include "pivot/inference/engine.hpp"

namespace pivot::inference::internal {

// A first layer whose input is [xyz-like columns | other columns], split so the xyz columns (and
// for SA1 the flag) are applied once per scene and the rest per parameter.
struct SplitLayer {
  int out = 0;
  PackedLinear point;  // the point columns (SA1: dx, dy, dz, flag; SA2/SA3: xyz) with the bias
  int n_point = 0;
  std::vector<float> w_param;  // SA1 only: [out, param_dim], the q columns
  // SA1 with contact_relative: [3, out], minus the q[9..11] columns, transposed. Object point j's
  // q_j = q - (0…0, x_j) gives W_q q_j = W_q q + w_contact_t^T x_j, a point-only part.
  std::vector<float> w_contact_t;
  PackedLinear w_feature;  // SA2/SA3: the feature columns, zero bias
};

struct ModelData {
  ModelConfig config;
  SplitLayer sa1_first, sa2_first, sa3_first;
  std::vector<PackedLinear> sa1, sa2, sa3;  // the layers after each first layer
  std::vector<PackedLinear> head;           // hidden layers (ReLU) then the logit layer
  PackedLinear dyn;
  bool has_dyn = false;
  double flops = 0.0;
};

// Parameters scored together through SA3 and the head (rows = kBlock × sa2 centroids).
constexpr int kBlock = 8;
// Rows per tile through the SA1 / SA2 MLPs.
constexpr int kTileRows = 96;

struct SceneData {
  bool valid = false;
  std::vector<float> xyz;  // n × 3, object first
  std::vector<float> flag;
  std::vector<int> c1, nb1, c2, nb2;
  std::vector<float> xyz2;  // sa1 centroids × 3
  std::vector<float> xyz3;  // sa2 centroids × 3
  // SA1 object rows (unique neighbour, centroid): the point-only first-layer part with bias.
  int n_obj_rows = 0;
  std::vector<int> obj_group;
  std::vector<int> obj_rows_point;  // the row's point index
  AlignedVector<float> obj_p0;      // n_obj_rows × sa1 first width
  // SA1 environment rows: fully parameter-independent, pooled once per scene.
  int n_env_rows = 0;
  std::vector<int> env_rows_point, env_group;
  AlignedVector<float> env_max;  // sa1 centroids × sa1 output width
  // SA2 rows (unique neighbour, centroid): W_xyz (x_j - x_c) + b and the neighbour index.
  int n_rows2 = 0;
  std::vector<int> rows2_point, rows2_group;
  AlignedVector<float> rows2_d;  // n_rows2 × sa2 first width
  AlignedVector<float> sa3_c;    // sa2 centroids × sa3 first width: W_xyz x_c + b
  std::vector<int> group3;       // kBlock × sa2 centroids: row → parameter slot
};

struct ThreadWorkspace {
  AlignedVector<float> tile_in, tile_a, tile_b;  // kTileRows × widest SA1/SA2 layer
  std::vector<float> uq;                         // sa1 first width: W_q · q
  AlignedVector<float> f1;                       // sa1 centroids × sa1 output width
  AlignedVector<float> g2;                       // sa1 centroids × sa2 first width
  AlignedVector<float> f2;                       // kBlock × sa2 centroids × sa2 output width
  AlignedVector<float> s3_a, s3_b;               // kBlock × sa2 centroids × widest sa3 layer
  AlignedVector<float> g3;                       // kBlock × sa3 output width
  AlignedVector<float> h_a, h_b;                 // kBlock × widest head layer
  AlignedVector<std::uint16_t> bf16;             // bf16 paths' scratch
  std::vector<float> point_in;                   // point-column inputs, rows × 4
  SceneData scene;                               // this thread's scene in score_samples
  AlignedVector<float> sa3_c_slots;              // kBlock × that scene's sa3_c
};

// Pool threads that run one function on thread indices 1..n-1 while the caller runs index 0.
class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  // Runs fn(ctx, i) for i in [0, n) (n <= threads), index 0 on the calling thread; returns when
  // all are done. Allocates nothing.
  void run(int n, void (*fn)(void*, int), void* ctx);

 private:
  void worker(int index);
  std::vector<std::thread> threads_;
  std::mutex mu_;
  std::condition_variable start_cv_, done_cv_;
  std::uint64_t generation_ = 0;
  int active_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  void (*fn_)(void*, int) = nullptr;
  void* ctx_ = nullptr;
};

struct EngineData {
  std::shared_ptr<const Model> model;
  EngineOptions options;
  Isa isa = Isa::kReference;
  const Kernels* kernels = nullptr;
  // The point columns and SA1's MLP: fp32 on every path (on the bf16 paths, AVX-512's kernels).
  const Kernels* kernels_fp32 = nullptr;
  std::vector<ThreadWorkspace> ws;
  SceneData scene;
  std::unique_ptr<ThreadPool> pool;
  // The call in flight (read by the pool threads): params / outputs, and for score_samples the
  // per-sample clouds.
  const float* params = nullptr;
  int n_params = 0;
  int n_active = 0;
  float* probabilities = nullptr;
  float* logits = nullptr;
  float* dynamics = nullptr;
  const float* sample_object_xyz = nullptr;
  const float* sample_env_xyz = nullptr;
};

}  // namespace pivot::inference::internal
