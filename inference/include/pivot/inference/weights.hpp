// pivot's weight file (.pvw, version 1; docs/inference.md "Weight file"): the model config and its
// named fp32 tensors, batch norm already folded. The training tool writes it with save_weights; the
// engine reads it with load_weights. Plain data, no engine state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "pivot/logs/status.hpp"

namespace pivot::inference {

/// One set-abstraction level with local grouping (SA1, SA2).
struct SetAbstractionConfig {
  int centroids = 0;     ///< FPS samples (centroids) taken from the level's input points.
  float radius = 0.0f;   ///< Ball-query radius, metres; squared in fp32 (radius * radius).
  int neighbours = 0;    ///< Ball-query neighbours per centroid.
  std::vector<int> mlp;  ///< Output widths of the shared MLP's layers, each Lin + ReLU.
};

/// The network's shape; defaults are the contract's defaults (about 290 MFLOP per sample).
struct ModelConfig {
  std::string model = "pointnet2_ssg_precondition";  ///< Must be exactly this.
  std::string version;                               ///< Free text (training run id).
  int n_object_points = 256;
  int n_env_points = 256;
  int param_dim = 12;
  SetAbstractionConfig sa1{128, 0.08f, 32, {64, 64, 128}};
  SetAbstractionConfig sa2{32, 0.20f, 32, {128, 128, 256}};
  std::vector<int> sa3_mlp{256, 512, 1024};
  std::vector<int> head{512, 256};  ///< Hidden head widths; the logit layer follows (1 output).
  bool dynamics_head = false;       ///< Adds dyn.0: Lin(head.back() → 3).
  /// Object point j's copy of q carries the contact point relative to the point itself,
  /// q[9..11] − x_j, instead of relative to the object's centroid (docs/inference.md). Needs
  /// param_dim >= 12. Optional in the config JSON (absent = false).
  bool contact_relative = false;
};

/// A named fp32 tensor, row-major. Weights are [out, in]; biases [out].
struct Tensor {
  std::string name;
  std::vector<std::uint64_t> shape;
  std::vector<float> data;  ///< product(shape) values.
};

/// Everything a weight file holds.
struct WeightFile {
  ModelConfig config;
  std::vector<Tensor> tensors;

  /// The tensor with this name, or nullptr.
  [[nodiscard]] const Tensor* find(const std::string& name) const;
};

/// The tensors a config requires, in file order, with their shapes (data left empty):
/// sa1.0.weight, sa1.0.bias, …, head.N.weight/bias (logit), dyn.0.* when dynamics_head.
[[nodiscard]] std::vector<Tensor> expected_tensors(const ModelConfig& config);

/// Checks the config is usable (the model name, positive counts and widths, centroids <= points,
/// radius finite and > 0) and that every expected tensor is present with the config's shape and the
/// right number of values, and that all values are finite. Extra tensors are an error too.
/// Messages: "missing tensor X", "tensor X has shape [a, b] but config wants [c, d]", "tensor X
/// holds n values but its shape needs m", "tensor X value i is not finite", "unexpected tensor X".
[[nodiscard]] logs::Status validate_weights(const WeightFile& weights);

/// Serialises to the version-1 byte layout (config JSON, tensors in the given order, CRC-32).
[[nodiscard]] std::vector<std::uint8_t> serialize_weights(const WeightFile& weights);

/// Parses version-1 bytes. Errors name the problem and byte offset: "truncated weight file at
/// offset N (reading X)", "wrong magic …", "unsupported weight file version N (this build reads
/// 1)", "checksum mismatch: file says 0x…, contents give 0x…", "bad config JSON: …", "unsupported
/// dtype D for tensor X", then everything validate_weights reports.
[[nodiscard]] logs::Status parse_weights(const std::uint8_t* data, std::size_t size,
                                         WeightFile* out);

/// validate_weights, then serialize_weights written to `path` (errors name the path).
[[nodiscard]] logs::Status save_weights(const WeightFile& weights, const std::string& path);

/// Reads `path` and parse_weights (errors are prefixed with the path).
[[nodiscard]] logs::Status load_weights(const std::string& path, WeightFile* out);

/// Random weights for `config` (seeded, deterministic): weights uniform in ±sqrt(6 / in) / 2,
/// biases uniform in ±0.05; for tests and benchmarks.
[[nodiscard]] WeightFile random_weights(const ModelConfig& config, std::uint64_t seed);

/// Config to and from the contract's JSON text.
[[nodiscard]] std::string config_to_json(const ModelConfig& config);
[[nodiscard]] logs::Status config_from_json(const std::string& json, ModelConfig* out);

}  // namespace pivot::inference
