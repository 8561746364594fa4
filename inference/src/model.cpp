// Model: validated weights split and packed for the engine's kernels.
#include <numeric>

#include "model_data.hpp"

namespace pivot::inference {

using internal::ModelData;
using internal::PackedLinear;
using logs::Status;

namespace {

const Tensor& get(const WeightFile& w, const std::string& name) { return *w.find(name); }

// Columns [c0, c0 + n) of a row-major [out, in] matrix.
std::vector<float> columns(const Tensor& t, int c0, int n) {
  const int out = static_cast<int>(t.shape[0]), in = static_cast<int>(t.shape[1]);
  std::vector<float> m(static_cast<std::size_t>(out) * n);
  for (int o = 0; o < out; ++o) {
    for (int c = 0; c < n; ++c) m[o * n + c] = t.data[static_cast<std::size_t>(o) * in + c0 + c];
  }
  return m;
}

PackedLinear pack(const WeightFile& w, const std::string& prefix) {
  const Tensor& weight = get(w, prefix + ".weight");
  const Tensor& bias = get(w, prefix + ".bias");
  return internal::pack_linear(weight.data.data(), bias.data.data(),
                               static_cast<int>(weight.shape[0]),
                               static_cast<int>(weight.shape[1]));
}

// The first layer of a level: the first n_point columns kept apart; the rest packed (feature) or
// kept as w_param (SA1).
internal::SplitLayer split(const WeightFile& w, const std::string& prefix, int n_point,
                           bool pack_rest) {
  const Tensor& weight = get(w, prefix + ".weight");
  const Tensor& bias = get(w, prefix + ".bias");
  const int out = static_cast<int>(weight.shape[0]), in = static_cast<int>(weight.shape[1]);
  internal::SplitLayer s;
  s.out = out;
  s.n_point = n_point;
  const std::vector<float> point = columns(weight, 0, n_point);
  s.point = internal::pack_linear(point.data(), bias.data.data(), out, n_point);
  std::vector<float> rest = columns(weight, n_point, in - n_point);
  if (pack_rest) {
    s.w_feature = internal::pack_linear(rest.data(), nullptr, out, in - n_point);
  } else {
    s.w_param = std::move(rest);
  }
  return s;
}

double mlp_flops(int in, const std::vector<int>& widths) {
  double f = 0.0;
  for (int o : widths) {
    f += 2.0 * in * o;
    in = o;
  }
  return f;
}

}  // namespace

Model::Model() : data_(std::make_unique<ModelData>()) {}
Model::~Model() = default;

const ModelConfig& Model::config() const { return data_->config; }
double Model::flops_per_sample() const { return data_->flops; }

Status Model::create(const WeightFile& weights, std::shared_ptr<const Model>* out) {
  PIVOT_RETURN_IF_ERROR(validate_weights(weights));
  std::shared_ptr<Model> m(new Model());
  ModelData& d = *m->data_;
  const ModelConfig& c = weights.config;
  d.config = c;
  d.sa1_first = split(weights, "sa1.0", 4, false);
  if (c.contact_relative) {
    internal::SplitLayer& f1 = d.sa1_first;
    const int pd = c.param_dim;
    f1.w_contact_t.resize(static_cast<std::size_t>(3 * f1.out));
    for (int k = 0; k < 3; ++k)
      for (int o = 0; o < f1.out; ++o)
        f1.w_contact_t[static_cast<std::size_t>(k * f1.out + o)] =
            -f1.w_param[static_cast<std::size_t>(o * pd + 9 + k)];
  }
  d.sa2_first = split(weights, "sa2.0", 3, true);
  d.sa3_first = split(weights, "sa3.0", 3, true);
  for (std::size_t i = 1; i < c.sa1.mlp.size(); ++i) {
    d.sa1.push_back(pack(weights, "sa1." + std::to_string(i)));
  }
  for (std::size_t i = 1; i < c.sa2.mlp.size(); ++i) {
    d.sa2.push_back(pack(weights, "sa2." + std::to_string(i)));
  }
  for (std::size_t i = 1; i < c.sa3_mlp.size(); ++i) {
    d.sa3.push_back(pack(weights, "sa3." + std::to_string(i)));
  }
  for (std::size_t i = 0; i <= c.head.size(); ++i) {
    d.head.push_back(pack(weights, "head." + std::to_string(i)));
  }
  d.has_dyn = c.dynamics_head;
  if (d.has_dyn) d.dyn = pack(weights, "dyn.0");
  std::vector<int> head = c.head;
  head.push_back(1);
  d.flops = static_cast<double>(c.sa1.centroids) * c.sa1.neighbours *
                mlp_flops(4 + c.param_dim, c.sa1.mlp) +
            static_cast<double>(c.sa2.centroids) * c.sa2.neighbours *
                mlp_flops(3 + c.sa1.mlp.back(), c.sa2.mlp) +
            c.sa2.centroids * mlp_flops(3 + c.sa2.mlp.back(), c.sa3_mlp) +
            mlp_flops(c.sa3_mlp.back(), head) + (c.dynamics_head ? 2.0 * c.head.back() * 3 : 0.0);
  *out = std::move(m);
  return Status::ok();
}

Status Model::load(const std::string& path, std::shared_ptr<const Model>* out) {
  WeightFile w;
  PIVOT_RETURN_IF_ERROR(load_weights(path, &w));
  return create(w, out);
}

}  // namespace pivot::inference
