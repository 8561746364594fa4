// The PointNet++ precondition engine (docs/inference.md): an immutable Model built from a weight
// file, and an Engine holding every mutable buffer, sized at creation for a maximum batch, so that
// set_scene and score allocate nothing. One scene (object + environment points, scene frame) and N
// skill-parameter vectors in, N success probabilities (and N planar dynamics deltas) out.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "pivot/inference/weights.hpp"
#include "pivot/logs/status.hpp"

namespace pivot::inference {

/// The kernel paths. kAuto picks the fastest fp32 path the CPU (and OS) allows: AVX-512, AVX2,
/// ref. The bf16 paths, AVX512-BF16 (vdpbf16ps) and AMX (tiles), round the layers' inputs and
/// weights to bf16 and accumulate in fp32 (probabilities within ~1e-2); they are used only when
/// asked for, by this enum or PIVOT_INFERENCE_ISA=avx512bf16|amx.
enum class Isa { kAuto, kReference, kAvx2, kAvx512, kAvx512Bf16, kAmx };

/// "auto", "ref", "avx2", "avx512", "avx512bf16", "amx".
[[nodiscard]] const char* isa_name(Isa isa);
/// Parses the names above; an unknown name is an error listing the valid ones.
[[nodiscard]] logs::Status parse_isa(std::string_view name, Isa* out);
/// Whether this CPU and OS can run the path (CPUID; for AMX also the Linux tile-data permission,
/// requested on first call). kAuto and kReference are always available.
[[nodiscard]] bool isa_available(Isa isa);
/// The path kAuto resolves to on this machine (the best fp32 path).
[[nodiscard]] Isa best_isa();

namespace internal {
struct ModelData;
struct EngineData;
}  // namespace internal

/// Network weights, validated against their config and pre-packed for every kernel layout.
/// Immutable once built; share one between engines (and threads) through shared_ptr.
class Model {
 public:
  /// Validates `weights` (validate_weights) and packs them.
  [[nodiscard]] static logs::Status create(const WeightFile& weights,
                                           std::shared_ptr<const Model>* out);
  /// load_weights + create.
  [[nodiscard]] static logs::Status load(const std::string& path,
                                         std::shared_ptr<const Model>* out);
  ~Model();
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  [[nodiscard]] const ModelConfig& config() const;
  /// Multiply-adds × 2 of one sample's forward pass as the contract defines it (no shared-work
  /// savings counted), e.g. about 290e6 for the default config.
  [[nodiscard]] double flops_per_sample() const;
  [[nodiscard]] const internal::ModelData& data() const { return *data_; }

 private:
  Model();
  std::unique_ptr<internal::ModelData> data_;
};

struct EngineOptions {
  /// Kernel path; kAuto defers to the env var PIVOT_INFERENCE_ISA
  /// (ref|avx2|avx512|avx512bf16|amx|auto) when set, else best_isa(). An explicit value here wins
  /// over the env var.
  Isa isa = Isa::kAuto;
  /// Threads scoring parameters (the caller's thread plus threads - 1 pool threads), 1..64.
  int threads = 1;
  /// Most parameter vectors one score() call accepts, >= 1.
  int max_batch = 256;
};

/// Probabilities (and dynamics) for one scene and a batch of parameters. Not thread-safe itself
/// (one caller at a time); it runs its own pool threads inside score().
class Engine {
 public:
  /// Checks the options (an unavailable ISA is an error naming it and what this CPU supports) and
  /// allocates every buffer for options.max_batch.
  [[nodiscard]] static logs::Status create(std::shared_ptr<const Model> model,
                                           const EngineOptions& options,
                                           std::unique_ptr<Engine>* out);
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  /// The scene: object_xyz n_object × 3 and env_xyz n_env × 3 (row-major, metres, scene frame:
  /// world axes, origin at the object points' centroid, see centre_scene). The counts must equal
  /// the config's n_object_points / n_env_points and every coordinate must be finite, else an error
  /// ("expected 256 object points, got 0", "object point 7 is not finite"). Runs sampling, ball
  /// query, grouping and all parameter-independent layer work. Allocates nothing.
  [[nodiscard]] logs::Status set_scene(const float* object_xyz, int n_object, const float* env_xyz,
                                       int n_env);

  /// Scores n parameter vectors (`params`: n × param_dim row-major, the encoding of
  /// docs/inference.md) against the current scene. Writes n probabilities in [0, 1]; `logits` (n)
  /// and `dynamics` (n × 3: dx, dy metres, dyaw radians) when non-null (dynamics needs a model with
  /// dynamics_head). Errors: no scene set, n < 0 or n > max_batch, a non-finite parameter value,
  /// and a non-finite output (weights that overflow float32): never a NaN probability.
  /// n = 0 is fine. Results do not depend on the thread count. Allocates nothing.
  [[nodiscard]] logs::Status score(const float* params, int n, float* probabilities,
                                   float* logits = nullptr, float* dynamics = nullptr);

  /// Scores n independent samples, each with its own scene: object_xyz n × n_object_points × 3,
  /// env_xyz n × n_env_points × 3 (scene frame, finite), params n × param_dim; outputs as score().
  /// Sampling and grouping run per sample, the samples split across the threads (the batch case a
  /// batched libtorch forward computes). Does not touch the scene set by set_scene. Errors name
  /// the sample ("score_samples: sample 3: object point 7 is not finite (x = nan)") and as score().
  /// Allocates nothing.
  [[nodiscard]] logs::Status score_samples(const float* object_xyz, const float* env_xyz,
                                           const float* params, int n, float* probabilities,
                                           float* logits = nullptr, float* dynamics = nullptr);

  [[nodiscard]] Isa isa() const;
  [[nodiscard]] int threads() const;
  [[nodiscard]] int max_batch() const;
  [[nodiscard]] const Model& model() const;

  /// Rows of the current scene the engine evaluates: distinct (neighbour, centroid) pairs of SA1
  /// with an object neighbour (evaluated per parameter) and with an environment neighbour
  /// (evaluated once per scene), and of SA2 (per parameter). For work accounting in benchmarks.
  struct SceneRows {
    int sa1_object = 0;
    int sa1_env = 0;
    int sa2 = 0;
  };
  [[nodiscard]] SceneRows scene_rows() const;

  /// The current scene's sampling and grouping, as the contract defines them (indices into the
  /// 512 scene points for SA1, into the SA1 centroids for SA2): centroids m, neighbours m × k.
  [[nodiscard]] std::span<const int> sa1_centroids() const;
  [[nodiscard]] std::span<const int> sa1_neighbours() const;
  [[nodiscard]] std::span<const int> sa2_centroids() const;
  [[nodiscard]] std::span<const int> sa2_neighbours() const;

 private:
  Engine();
  std::unique_ptr<internal::EngineData> data_;
};

/// Moves both clouds into the scene frame in place: subtracts the centroid of the n_object object
/// points (returned in p_centroid, metres, in the clouds' input frame) from every point.
void centre_scene(float* object_xyz, int n_object, float* env_xyz, int n_env, float p_centroid[3]);

}  // namespace pivot::inference
