// Engine: options, input checks, the thread pool, and the public calls around forward.cpp.
#include "pivot/inference/engine.hpp"

#include <cmath>
#include <cstdlib>

#include "forward.hpp"

namespace pivot::inference {

using internal::EngineData;
using logs::Status;

namespace internal {

ThreadPool::ThreadPool(int threads) {
  for (int i = 1; i < threads; ++i) threads_.emplace_back([this, i] { worker(i); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void ThreadPool::run(int n, void (*fn)(void*, int), void* ctx) {
  if (n > 1) {
    std::lock_guard<std::mutex> lock(mu_);
    fn_ = fn;
    ctx_ = ctx;
    active_ = n;
    pending_ = n - 1;
    ++generation_;
  }
  if (n > 1) start_cv_.notify_all();
  fn(ctx, 0);
  if (n > 1) {
    std::unique_lock<std::mutex> lock(mu_);
    done_cv_.wait(lock, [this] { return pending_ == 0; });
  }
}

void ThreadPool::worker(int index) {
  std::uint64_t seen = 0;
  for (;;) {
    void (*fn)(void*, int) = nullptr;
    void* ctx = nullptr;
    {
      std::unique_lock<std::mutex> lock(mu_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      if (index >= active_) continue;
      fn = fn_;
      ctx = ctx_;
    }
    fn(ctx, index);
    {
      std::lock_guard<std::mutex> lock(mu_);
      --pending_;
    }
    done_cv_.notify_one();
  }
}

}  // namespace internal

namespace {

internal::ScoreCall call_of(const EngineData& e) {
  return {e.params, e.probabilities, e.logits, e.dynamics};
}

int share_begin(const EngineData& e, int t) {
  return static_cast<int>(static_cast<long long>(e.n_params) * t / e.n_active);
}

// Thread t of n_active scores the t-th contiguous share of the parameters.
void score_share(void* ctx, int t) {
  EngineData& e = *static_cast<EngineData*>(ctx);
  internal::score_range(e, e.scene, e.ws[t], call_of(e), share_begin(e, t), share_begin(e, t + 1));
}

// Thread t of n_active prepares and scores the t-th contiguous share of the samples, each against
// its own scene, in the thread's own scene buffers.
void sample_share(void* ctx, int t) {
  EngineData& e = *static_cast<EngineData*>(ctx);
  internal::score_samples_range(e, e.ws[t], call_of(e), e.sample_object_xyz, e.sample_env_xyz,
                                share_begin(e, t), share_begin(e, t + 1));
}

std::string available_list() {
  std::string s = "ref";
  for (Isa i : {Isa::kAvx2, Isa::kAvx512, Isa::kAvx512Bf16, Isa::kAmx}) {
    if (isa_available(i)) s += std::string(", ") + isa_name(i);
  }
  return s;
}

Status check_points(const char* what, const float* xyz, int n, int want) {
  if (n != want) {
    return Status::error(std::string("expected ") + std::to_string(want) + " " + what +
                         " points, got " + std::to_string(n));
  }
  if (n > 0 && xyz == nullptr) return Status::error(std::string(what) + " points are null");
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      if (!std::isfinite(xyz[3 * i + d])) {
        return Status::error(std::string(what) + " point " + std::to_string(i) +
                             " is not finite (" + "xyz"[d] + " = " +
                             std::to_string(xyz[3 * i + d]) + ")");
      }
    }
  }
  return Status::ok();
}

}  // namespace

Engine::Engine() : data_(std::make_unique<EngineData>()) {}
Engine::~Engine() = default;

Status Engine::create(std::shared_ptr<const Model> model, const EngineOptions& options,
                      std::unique_ptr<Engine>* out) {
  if (model == nullptr) return Status::error("Engine::create: no model");
  if (options.threads < 1 || options.threads > 64) {
    return Status::error("threads = " + std::to_string(options.threads) + " is not in 1..64");
  }
  if (options.max_batch < 1) {
    return Status::error("max_batch = " + std::to_string(options.max_batch) + " must be >= 1");
  }
  Isa isa = options.isa;
  if (isa == Isa::kAuto) {
    if (const char* env = std::getenv("PIVOT_INFERENCE_ISA"); env != nullptr && *env != '\0') {
      PIVOT_RETURN_IF_ERROR(parse_isa(env, &isa).with_context("PIVOT_INFERENCE_ISA"));
    }
  }
  if (isa == Isa::kAuto) isa = best_isa();
  if (!isa_available(isa)) {
    return Status::error(std::string("inference ISA ") + isa_name(isa) +
                         " is not available on this CPU (available: " + available_list() + ")");
  }
  std::unique_ptr<Engine> e(new Engine());
  EngineData& d = *e->data_;
  d.model = std::move(model);
  d.options = options;
  d.isa = isa;
  d.kernels = &internal::kernels_for(isa);
  d.kernels_fp32 = internal::is_bf16(isa) ? &internal::kernels_for(Isa::kAvx512) : d.kernels;
  internal::allocate_buffers(d);
  d.pool = std::make_unique<internal::ThreadPool>(options.threads);
  *out = std::move(e);
  return Status::ok();
}

Status Engine::set_scene(const float* object_xyz, int n_object, const float* env_xyz, int n_env) {
  EngineData& d = *data_;
  const ModelConfig& c = d.model->config();
  d.scene.valid = false;
  PIVOT_RETURN_IF_ERROR(check_points("object", object_xyz, n_object, c.n_object_points));
  PIVOT_RETURN_IF_ERROR(check_points("env", env_xyz, n_env, c.n_env_points));
  float* xyz = d.scene.xyz.data();
  for (int i = 0; i < 3 * n_object; ++i) xyz[i] = object_xyz[i];
  for (int i = 0; i < 3 * n_env; ++i) xyz[3 * n_object + i] = env_xyz[i];
  internal::prepare_scene(d, d.scene, d.ws[0]);
  return Status::ok();
}

namespace {

Status check_call(const EngineData& d, const float* params, int n, const float* probabilities,
                  const float* dynamics) {
  const ModelConfig& c = d.model->config();
  if (n < 0) return Status::error("score: negative parameter count " + std::to_string(n));
  if (n > d.options.max_batch) {
    return Status::error("score: " + std::to_string(n) +
                         " parameters exceed the configured maximum batch of " +
                         std::to_string(d.options.max_batch));
  }
  if (n == 0) return Status::ok();
  if (params == nullptr || probabilities == nullptr) {
    return Status::error("score: null parameters or output");
  }
  if (dynamics != nullptr && !c.dynamics_head) {
    return Status::error("score: dynamics requested but the model has no dynamics head");
  }
  for (int i = 0; i < n * c.param_dim; ++i) {
    if (!std::isfinite(params[i])) {
      return Status::error("score: parameter " + std::to_string(i / c.param_dim) + " value " +
                           std::to_string(i % c.param_dim) + " is not finite");
    }
  }
  return Status::ok();
}

}  // namespace

namespace {

// Weights that are finite but huge can overflow to inf or NaN: such a result is an error, never a
// probability.
Status check_outputs(const float* probabilities, const float* logits, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(probabilities[i]) || (logits && std::isnan(logits[i]))) {
      return Status::error("the model's output for parameter " + std::to_string(i) +
                           " is not finite (the weights overflow float32)");
    }
  }
  return Status::ok();
}

}  // namespace

Status Engine::score(const float* params, int n, float* probabilities, float* logits,
                     float* dynamics) {
  EngineData& d = *data_;
  if (!d.scene.valid) return Status::error("score: no scene set (call set_scene first)");
  PIVOT_RETURN_IF_ERROR(check_call(d, params, n, probabilities, dynamics));
  if (n == 0) return Status::ok();
  d.params = params;
  d.n_params = n;
  d.probabilities = probabilities;
  d.logits = logits;
  d.dynamics = dynamics;
  // Whole blocks per thread where possible, so small batches do not spread thin.
  const int blocks = (n + internal::kBlock - 1) / internal::kBlock;
  d.n_active = std::min(d.options.threads, blocks);
  d.pool->run(d.n_active, score_share, &d);
  return check_outputs(probabilities, logits, n);
}

Status Engine::score_samples(const float* object_xyz, const float* env_xyz, const float* params,
                             int n, float* probabilities, float* logits, float* dynamics) {
  EngineData& d = *data_;
  const ModelConfig& c = d.model->config();
  PIVOT_RETURN_IF_ERROR(check_call(d, params, n, probabilities, dynamics));
  if (n == 0) return Status::ok();
  for (int i = 0; i < n; ++i) {
    const float* obj = object_xyz + static_cast<std::size_t>(i) * c.n_object_points * 3;
    const float* env = env_xyz + static_cast<std::size_t>(i) * c.n_env_points * 3;
    Status st = check_points("object", obj, c.n_object_points, c.n_object_points);
    if (st.is_ok()) st = check_points("env", env, c.n_env_points, c.n_env_points);
    if (!st.is_ok()) {
      return Status::error("score_samples: sample " + std::to_string(i) + ": " + st.message());
    }
  }
  d.params = params;
  d.n_params = n;
  d.probabilities = probabilities;
  d.logits = logits;
  d.dynamics = dynamics;
  d.sample_object_xyz = object_xyz;
  d.sample_env_xyz = env_xyz;
  d.n_active = std::min(d.options.threads, (n + internal::kBlock - 1) / internal::kBlock);
  d.pool->run(d.n_active, sample_share, &d);
  return check_outputs(probabilities, logits, n);
}

Isa Engine::isa() const { return data_->isa; }
int Engine::threads() const { return data_->options.threads; }
int Engine::max_batch() const { return data_->options.max_batch; }
const Model& Engine::model() const { return *data_->model; }
Engine::SceneRows Engine::scene_rows() const {
  const internal::SceneData& s = data_->scene;
  return {s.n_obj_rows, s.n_env_rows, s.n_rows2};
}
std::span<const int> Engine::sa1_centroids() const { return data_->scene.c1; }
std::span<const int> Engine::sa1_neighbours() const { return data_->scene.nb1; }
std::span<const int> Engine::sa2_centroids() const { return data_->scene.c2; }
std::span<const int> Engine::sa2_neighbours() const { return data_->scene.nb2; }

void centre_scene(float* object_xyz, int n_object, float* env_xyz, int n_env, float p_centroid[3]) {
  double sum[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i < n_object; ++i) {
    for (int d = 0; d < 3; ++d) sum[d] += object_xyz[3 * i + d];
  }
  for (int d = 0; d < 3; ++d) {
    p_centroid[d] = n_object > 0 ? static_cast<float>(sum[d] / n_object) : 0.0f;
  }
  for (int i = 0; i < n_object; ++i) {
    for (int d = 0; d < 3; ++d) object_xyz[3 * i + d] -= p_centroid[d];
  }
  for (int i = 0; i < n_env; ++i) {
    for (int d = 0; d < 3; ++d) env_xyz[3 * i + d] -= p_centroid[d];
  }
}

}  // namespace pivot::inference
