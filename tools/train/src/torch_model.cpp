#include "pivot/train/torch_model.hpp"

#include <dlfcn.h>
#include <malloc.h>

#include <random>
#include <stdexcept>
#include <string>

namespace pivot::train {

namespace {

namespace F = torch::nn::functional;

// x [B, N, C] gathered at idx [B, ...] (int64 into N) → [B, ..., C].
torch::Tensor gather_points(const torch::Tensor& x, const torch::Tensor& idx) {
  const int64_t b = x.size(0), n = x.size(1), c = x.size(2);
  std::vector<int64_t> offset_shape(static_cast<std::size_t>(idx.dim()), 1);
  offset_shape[0] = b;
  const torch::Tensor offset = (torch::arange(b, idx.options()) * n).reshape(offset_shape);
  const torch::Tensor flat = (idx + offset).reshape({-1});
  std::vector<int64_t> out_shape(idx.sizes().begin(), idx.sizes().end());
  out_shape.push_back(c);
  return x.reshape({b * n, c}).index_select(0, flat).reshape(out_shape);
}

// Applies `layer` to the last dimension of x (any leading dims).
template <typename Fn>
torch::Tensor on_rows(const torch::Tensor& x, Fn&& layer) {
  std::vector<int64_t> shape(x.sizes().begin(), x.sizes().end());
  torch::Tensor y = layer(x.reshape({-1, shape.back()}));
  shape.back() = y.size(1);
  return y.reshape(shape);
}

// The three set-abstraction levels, with `mlp(level, x)` applying a level's shared MLP.
template <typename MlpFn>
torch::Tensor backbone(const BatchTensors& b, MlpFn&& mlp) {
  // SA1: relative positions and point features of each neighbourhood, MLP, max over neighbours.
  const torch::Tensor xyz1 = gather_points(b.xyz, b.sa1_centroids);
  const torch::Tensor rel1 = gather_points(b.xyz, b.sa1_groups) - xyz1.unsqueeze(2);
  const torch::Tensor in1 = torch::cat({rel1, gather_points(b.features, b.sa1_groups)}, -1);
  const torch::Tensor f1 = std::get<0>(mlp(0, in1).max(2));
  // SA2 over the SA1 centroids.
  const torch::Tensor xyz2 = gather_points(xyz1, b.sa2_centroids);
  const torch::Tensor rel2 = gather_points(xyz1, b.sa2_groups) - xyz2.unsqueeze(2);
  const torch::Tensor in2 = torch::cat({rel2, gather_points(f1, b.sa2_groups)}, -1);
  const torch::Tensor f2 = std::get<0>(mlp(1, in2).max(2));
  // SA3 (global): absolute centroid positions with their features, max over all centroids.
  return std::get<0>(mlp(2, torch::cat({xyz2, f2}, -1)).max(1));
}

std::string layer_name(const char* block, std::size_t i, const char* what) {
  return std::string(block) + "." + std::to_string(i) + "." + what;
}

inference::Tensor to_file_tensor(const std::string& name, const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kFloat32).contiguous();
  inference::Tensor out;
  out.name = name;
  for (int64_t d : c.sizes()) out.shape.push_back(static_cast<std::uint64_t>(d));
  out.data.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  return out;
}

torch::Tensor from_file_tensor(const inference::WeightFile& w, const std::string& name) {
  const inference::Tensor* t = w.find(name);
  if (t == nullptr) throw std::invalid_argument("weight file has no tensor " + name);
  std::vector<int64_t> shape(t->shape.begin(), t->shape.end());
  return torch::from_blob(const_cast<float*>(t->data.data()), shape, torch::kFloat32).clone();
}

// Folds linear i of `mlp` with its batch norm (eval statistics): W' = s W, b' = s (b − μ) + β with
// s = γ / sqrt(σ² + ε), in double.
void fold_into(const MlpImpl& mlp, const char* block, std::vector<inference::Tensor>& out) {
  for (std::size_t i = 0; i < mlp.linears.size(); ++i) {
    const auto& lin = mlp.linears[i];
    const auto& bn = mlp.norms[i];
    const torch::Tensor s = bn->weight.to(torch::kFloat64) /
                            torch::sqrt(bn->running_var.to(torch::kFloat64) + bn->options.eps());
    const torch::Tensor w = lin->weight.to(torch::kFloat64) * s.unsqueeze(1);
    const torch::Tensor bias =
        (lin->bias.to(torch::kFloat64) - bn->running_mean.to(torch::kFloat64)) * s +
        bn->bias.to(torch::kFloat64);
    out.push_back(to_file_tensor(layer_name(block, i, "weight"), w));
    out.push_back(to_file_tensor(layer_name(block, i, "bias"), bias));
  }
}

}  // namespace

void set_up_torch_runtime() {
  using SetThreads = void (*)(int);
  if (void* f = dlsym(RTLD_DEFAULT, "openblas_set_num_threads")) reinterpret_cast<SetThreads>(f)(1);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest; larger blocks: M_MMAP_MAX 0 below
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_MMAP_MAX, 0);
}

BatchTensors make_batch(const std::vector<NetInput>& inputs, std::size_t first, std::size_t count,
                        const inference::ModelConfig& config) {
  const int64_t b = static_cast<int64_t>(count);
  const int64_t p = config.n_object_points + config.n_env_points;
  const int64_t pd = config.param_dim;
  const int64_t m1 = config.sa1.centroids, k1 = config.sa1.neighbours;
  const int64_t m2 = config.sa2.centroids, k2 = config.sa2.neighbours;
  BatchTensors t;
  t.xyz = torch::empty({b, p, 3});
  t.features = torch::zeros({b, p, 1 + pd});
  t.sa1_centroids = torch::empty({b, m1}, torch::kInt64);
  t.sa1_groups = torch::empty({b, m1, k1}, torch::kInt64);
  t.sa2_centroids = torch::empty({b, m2}, torch::kInt64);
  t.sa2_groups = torch::empty({b, m2, k2}, torch::kInt64);
  t.labels = torch::empty({b});
  t.reached_delta = torch::zeros({b, 3});
  t.has_reached = torch::zeros({b});
  auto copy_ints = [](const std::vector<int>& from, int64_t* to) {
    for (std::size_t i = 0; i < from.size(); ++i) to[i] = from[i];
  };
  for (int64_t s = 0; s < b; ++s) {
    const NetInput& in = inputs[first + static_cast<std::size_t>(s)];
    std::copy(in.xyz.begin(), in.xyz.end(), t.xyz.data_ptr<float>() + s * p * 3);
    float* f = t.features.data_ptr<float>() + s * p * (1 + pd);
    for (int64_t i = 0; i < config.n_object_points; ++i) {
      f[i * (1 + pd)] = 1.0f;
      std::copy(in.q.begin(), in.q.begin() + pd, f + i * (1 + pd) + 1);
      // contact_relative: the contact point relative to this point (docs/inference.md).
      if (config.contact_relative)
        for (int64_t k = 0; k < 3; ++k)
          f[i * (1 + pd) + 1 + 9 + k] -= in.xyz[static_cast<std::size_t>(3 * i + k)];
    }
    copy_ints(in.sa1_centroids, t.sa1_centroids.data_ptr<int64_t>() + s * m1);
    copy_ints(in.sa1_groups, t.sa1_groups.data_ptr<int64_t>() + s * m1 * k1);
    copy_ints(in.sa2_centroids, t.sa2_centroids.data_ptr<int64_t>() + s * m2);
    copy_ints(in.sa2_groups, t.sa2_groups.data_ptr<int64_t>() + s * m2 * k2);
    t.labels.data_ptr<float>()[s] = static_cast<float>(in.label);
    if (in.has_reached_delta) {
      std::copy(in.reached_delta.begin(), in.reached_delta.end(),
                t.reached_delta.data_ptr<float>() + s * 3);
      t.has_reached.data_ptr<float>()[s] = 1.0f;
    }
  }
  return t;
}

MlpImpl::MlpImpl(int in, const std::vector<int>& widths) {
  for (std::size_t i = 0; i < widths.size(); ++i) {
    linears.push_back(register_module("lin" + std::to_string(i), torch::nn::Linear(in, widths[i])));
    norms.push_back(register_module("bn" + std::to_string(i), torch::nn::BatchNorm1d(widths[i])));
    in = widths[i];
  }
}

torch::Tensor MlpImpl::forward(torch::Tensor x) {
  for (std::size_t i = 0; i < linears.size(); ++i) {
    x = on_rows(x, [&](const torch::Tensor& r) { return torch::relu(norms[i](linears[i](r))); });
  }
  return x;
}

PointNetImpl::PointNetImpl(const inference::ModelConfig& c) : config(c) {
  sa1 = register_module("sa1", Mlp(3 + 1 + c.param_dim, c.sa1.mlp));
  sa2 = register_module("sa2", Mlp(3 + c.sa1.mlp.back(), c.sa2.mlp));
  sa3 = register_module("sa3", Mlp(3 + c.sa2.mlp.back(), c.sa3_mlp));
  head = register_module("head", Mlp(c.sa3_mlp.back(), c.head));
  logit = register_module("logit", torch::nn::Linear(c.head.back(), 1));
  if (c.dynamics_head) dyn = register_module("dyn", torch::nn::Linear(c.head.back(), 3));
  dropout = register_module("dropout", torch::nn::Dropout(0.5));
}

NetOutput PointNetImpl::forward(const BatchTensors& b) {
  Mlp* levels[3] = {&sa1, &sa2, &sa3};
  torch::Tensor x = backbone(
      b, [&](int level, const torch::Tensor& in) { return (*levels[level])->forward(in); });
  // Head: Lin → BN → ReLU → dropout per hidden layer (dropout is the identity in eval mode).
  for (std::size_t i = 0; i < head->linears.size(); ++i)
    x = dropout(torch::relu(head->norms[i](head->linears[i](x))));
  NetOutput out;
  out.logit = logit(x).squeeze(1);
  if (dyn) out.reached_delta = dyn(x);
  return out;
}

std::vector<inference::Tensor> PointNetImpl::folded_tensors() const {
  std::vector<inference::Tensor> out;
  torch::NoGradGuard no_grad;
  fold_into(*sa1, "sa1", out);
  fold_into(*sa2, "sa2", out);
  fold_into(*sa3, "sa3", out);
  fold_into(*head, "head", out);
  const std::size_t n = config.head.size();
  out.push_back(to_file_tensor(layer_name("head", n, "weight"), logit->weight));
  out.push_back(to_file_tensor(layer_name("head", n, "bias"), logit->bias));
  if (dyn) {
    out.push_back(to_file_tensor("dyn.0.weight", dyn->weight));
    out.push_back(to_file_tensor("dyn.0.bias", dyn->bias));
  }
  return out;
}

void PointNetImpl::randomize(std::uint64_t seed, const BatchTensors& calibration) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  auto fill = [&](torch::Tensor t, float lo, float hi) {
    float* p = t.data_ptr<float>();
    for (int64_t i = 0; i < t.numel(); ++i) p[i] = lo + (hi - lo) * u(rng);
  };
  auto fill_linear = [&](torch::nn::Linear& lin) {
    const float a = std::sqrt(6.0f / static_cast<float>(lin->weight.size(1)));
    fill(lin->weight, -a, a);
    fill(lin->bias, -0.1f, 0.1f);
  };
  std::vector<torch::nn::BatchNorm1d*> norms;
  {
    torch::NoGradGuard no_grad;
    for (Mlp* m : {&sa1, &sa2, &sa3, &head}) {
      for (auto& lin : (*m)->linears) fill_linear(lin);
      for (auto& bn : (*m)->norms) {
        fill(bn->weight, 0.5f, 1.5f);
        fill(bn->bias, -0.1f, 0.1f);
        norms.push_back(&bn);
      }
    }
    fill_linear(logit);
    if (dyn) fill_linear(dyn);
  }
  // Momentum 1: one training-mode pass replaces the running statistics with the batch's.
  for (auto* bn : norms) (*bn)->options.momentum(1.0);
  {
    torch::NoGradGuard no_grad;
    train();
    (void)forward(calibration);
  }
  eval();
  for (auto* bn : norms) (*bn)->options.momentum(0.1);
}

torch::Tensor folded_forward(const inference::WeightFile& w, const BatchTensors& b,
                             torch::Tensor* reached_delta) {
  const inference::ModelConfig& c = w.config;
  auto lin_relu = [&](const char* block, std::size_t i, const torch::Tensor& x) {
    const torch::Tensor weight = from_file_tensor(w, layer_name(block, i, "weight"));
    const torch::Tensor bias = from_file_tensor(w, layer_name(block, i, "bias"));
    return torch::relu(
        on_rows(x, [&](const torch::Tensor& r) { return F::linear(r, weight, bias); }));
  };
  const char* names[3] = {"sa1", "sa2", "sa3"};
  const std::size_t depth[3] = {c.sa1.mlp.size(), c.sa2.mlp.size(), c.sa3_mlp.size()};
  torch::Tensor x = backbone(b, [&](int level, torch::Tensor in) {
    for (std::size_t i = 0; i < depth[level]; ++i) in = lin_relu(names[level], i, in);
    return in;
  });
  for (std::size_t i = 0; i < c.head.size(); ++i) x = lin_relu("head", i, x);
  const std::size_t n = c.head.size();
  const torch::Tensor logit = F::linear(x, from_file_tensor(w, layer_name("head", n, "weight")),
                                        from_file_tensor(w, layer_name("head", n, "bias")));
  if (reached_delta != nullptr && c.dynamics_head) {
    *reached_delta =
        F::linear(x, from_file_tensor(w, "dyn.0.weight"), from_file_tensor(w, "dyn.0.bias"));
  }
  return logit.squeeze(1);
}

inference::WeightFile export_weights(const PointNet& net, const std::string& version) {
  inference::WeightFile w;
  w.config = net->config;
  w.config.version = version;
  w.tensors = net->folded_tensors();
  return w;
}

}  // namespace pivot::train
