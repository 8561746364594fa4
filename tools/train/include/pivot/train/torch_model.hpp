// The precondition network in libtorch (docs/inference.md "Network"), for training, export and as
// the engine's test oracle. This header includes torch: only the trainer's sources, its tests and
// the libtorch benchmark include it.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "pivot/inference/weights.hpp"
#include "pivot/train/prepare.hpp"

namespace pivot::train {

// Process settings under which torch on a few cores is not slowed by its surroundings (measured
// 20x on 2 cores): OpenBLAS, when it is the BLAS loaded (Debian's libtorch takes the one the
// alternatives name; found with dlsym), is pinned to one thread, since torch runs its own threads
// around it; glibc's mmap threshold is raised to its maximum (32 MiB), larger blocks are kept off
// mmap too (M_MMAP_MAX 0) and the trim threshold is 1 GiB, so activation tensors are reused from
// the heap instead of being mapped, zeroed by the kernel and unmapped on every forward. The trainer
// and the training tests call it.
void set_up_torch_runtime();

// A batch of prepared inputs as tensors (B samples, P = object + env points).
struct BatchTensors {
  torch::Tensor xyz;            // [B, P, 3] float, scene frame, metres
  torch::Tensor features;       // [B, P, 1 + param_dim] float: flag, then q (zeros for env points)
  torch::Tensor sa1_centroids;  // [B, M1] int64 into P
  torch::Tensor sa1_groups;     // [B, M1, K1] int64 into P
  torch::Tensor sa2_centroids;  // [B, M2] int64 into M1
  torch::Tensor sa2_groups;     // [B, M2, K2] int64 into M1
  torch::Tensor labels;         // [B] float 0/1
  torch::Tensor reached_delta;  // [B, 3] float (zeros where unknown)
  torch::Tensor has_reached;    // [B] float 1 where reached_delta is known
};

// Stacks inputs[first, first + count) (each prepared with `config`) into tensors.
[[nodiscard]] BatchTensors make_batch(const std::vector<NetInput>& inputs, std::size_t first,
                                      std::size_t count, const inference::ModelConfig& config);

// A stack of Lin → BatchNorm → ReLU layers applied to the last dimension (BN over all other dims).
class MlpImpl : public torch::nn::Module {
 public:
  MlpImpl(int in, const std::vector<int>& widths);
  torch::Tensor forward(torch::Tensor x);
  std::vector<torch::nn::Linear> linears;
  std::vector<torch::nn::BatchNorm1d> norms;
};
TORCH_MODULE(Mlp);

struct NetOutput {
  torch::Tensor logit;          // [B]
  torch::Tensor reached_delta;  // [B, 3], undefined without the dynamics head
};

// The network with batch norm and (training only) dropout 0.5 in the head. Copy semantics of a
// torch module holder (shared); use clone() for a deep copy.
class PointNetImpl : public torch::nn::Module {
 public:
  explicit PointNetImpl(const inference::ModelConfig& config);
  NetOutput forward(const BatchTensors& batch);

  // Eval-mode parameters with batch norm folded into each linear layer, named and shaped as the
  // weight file wants (computed in double, stored as float).
  [[nodiscard]] std::vector<inference::Tensor> folded_tensors() const;
  // For tests and benchmarks of an untrained network: He-uniform weights (U(±sqrt(6 / in)), which
  // keep activations from fading through the layers), biases U(±0.1), random batch-norm affine
  // terms (gamma U(0.5, 1.5), beta U(±0.1)), all seeded; then the running statistics are set to the
  // batch statistics of `calibration` (a training-mode pass), so eval-mode outputs vary with the
  // input as a trained network's do and folding is far from the identity. Leaves eval mode.
  void randomize(std::uint64_t seed, const BatchTensors& calibration);

  inference::ModelConfig config;
  Mlp sa1{nullptr}, sa2{nullptr}, sa3{nullptr}, head{nullptr};
  torch::nn::Linear logit{nullptr}, dyn{nullptr};
  torch::nn::Dropout dropout{nullptr};
};
TORCH_MODULE(PointNet);

// The same network evaluated from folded tensors (Lin + ReLU only, no batch norm): the exported
// file's semantics, in torch. Returns logits [B]; `reached_delta` receives [B, 3] if dyn.0 is
// there.
[[nodiscard]] torch::Tensor folded_forward(const inference::WeightFile& weights,
                                           const BatchTensors& batch,
                                           torch::Tensor* reached_delta = nullptr);

// Exports `net` (folded, eval-mode running statistics) as a weight file; config.version = version.
[[nodiscard]] inference::WeightFile export_weights(const PointNet& net, const std::string& version);

}  // namespace pivot::train
