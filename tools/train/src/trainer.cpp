#include "pivot/train/trainer.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

#include "pivot/train/torch_model.hpp"

namespace pivot::train {

namespace {

using Clock = std::chrono::steady_clock;

std::string format_duration(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, s / 60 % 60);
  else
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  return buf;
}

void check_options(const TrainOptions& o, const inference::ModelConfig& config) {
  if (o.epochs < 1) throw std::invalid_argument("epochs must be at least 1");
  if (o.batch < 2) throw std::invalid_argument("batch must be at least 2 (batch norm needs two)");
  if (!(o.lr > 0)) throw std::invalid_argument("learning rate must be positive");
  if (!(o.warmup_epochs >= 0 && o.warmup_epochs < o.epochs))
    throw std::invalid_argument("warm-up must be at least 0 and shorter than the run's epochs");
  if (!(o.split.low < o.split.high))
    throw std::invalid_argument("test split: low scale must be below high scale");
  if (!(o.validation_share >= 0 && o.validation_share < 1))
    throw std::invalid_argument("validation share must be in [0, 1)");
  if (!(o.dynamics_weight >= 0 && std::isfinite(o.dynamics_weight)))
    throw std::invalid_argument("dynamics weight must be finite and at least 0");
  const logs::Status s = inference::validate_weights(inference::random_weights(config, 0));
  if (!s.is_ok()) throw std::invalid_argument("model " + s.message());
  if (config.param_dim != 12)
    throw std::invalid_argument("the dataset's parameters have 12 floats; config param_dim is " +
                                std::to_string(config.param_dim));
}

// Eval-mode probabilities of `net` on prepared inputs, in batches of up to 256.
std::vector<float> predict(PointNet& net, const std::vector<NetInput>& inputs,
                           const inference::ModelConfig& config) {
  torch::NoGradGuard no_grad;
  net->eval();
  std::vector<float> out;
  out.reserve(inputs.size());
  for (std::size_t first = 0; first < inputs.size(); first += 256) {
    const std::size_t count = std::min<std::size_t>(256, inputs.size() - first);
    const torch::Tensor p =
        torch::sigmoid(net->forward(make_batch(inputs, first, count, config)).logit);
    out.insert(out.end(), p.data_ptr<float>(), p.data_ptr<float>() + count);
  }
  return out;
}

struct Progress {
  std::FILE* out = nullptr;
  bool tty = false;
  Clock::time_point start = Clock::now();
  std::size_t done = 0, total = 0;

  void step(int epoch, int epochs, std::size_t batch, std::size_t batches, double loss) {
    if (out == nullptr || !tty) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    const double rate = elapsed > 0 ? done / elapsed : 0.0;
    const double eta = rate > 0 ? (total - done) / rate : 0.0;
    std::fprintf(out, "\repoch %d/%d  batch %zu/%zu  loss %.4f  %.0f samples/s  ETA %s   ", epoch,
                 epochs, batch, batches, loss, rate, format_duration(eta).c_str());
    std::fflush(out);
  }
  void epoch_done(const EpochReport& r, int epochs) {
    if (out == nullptr) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    const double rate = elapsed > 0 ? done / elapsed : 0.0;
    const double eta = rate > 0 ? (total - done) / rate : 0.0;
    char validation[96] = "";
    if (r.validation.n > 0)
      std::snprintf(validation, sizeof validation, " | val loss %.4f acc %.3f prec %.3f rec %.3f",
                    r.validation.loss, r.validation.accuracy, r.validation.precision,
                    r.validation.recall);
    std::fprintf(out,
                 "%sepoch %d/%d  lr %.2e  train loss %.4f acc %.3f prec %.3f rec %.3f%s | test "
                 "loss %.4f acc %.3f prec %.3f rec %.3f | %.0f samples/s  ETA %s\n",
                 tty ? "\r" : "", r.epoch, epochs, r.lr, r.train.loss, r.train.accuracy,
                 r.train.precision, r.train.recall, validation, r.test.loss, r.test.accuracy,
                 r.test.precision, r.test.recall, rate, format_duration(eta).c_str());
    std::fflush(out);
  }
};

void set_learning_rate(torch::optim::Adam& adam, double lr) {
  for (torch::optim::OptimizerParamGroup& g : adam.param_groups())
    static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

}  // namespace

const char* lr_schedule_name(LrSchedule s) {
  switch (s) {
    case LrSchedule::kConstant:
      return "constant";
    case LrSchedule::kCosine:
      return "cosine";
    case LrSchedule::kStep:
      return "step";
  }
  return "?";
}

logs::Status parse_lr_schedule(std::string_view name, LrSchedule* out) {
  for (LrSchedule s : {LrSchedule::kConstant, LrSchedule::kCosine, LrSchedule::kStep}) {
    if (name == lr_schedule_name(s)) {
      *out = s;
      return logs::Status::ok();
    }
  }
  return logs::Status::error("unknown learning-rate schedule \"" + std::string(name) +
                             "\" (use constant, cosine or step)");
}

double learning_rate(const TrainOptions& o, std::size_t step, std::size_t total_steps,
                     std::size_t steps_per_epoch) {
  const auto warm = static_cast<std::size_t>(
      std::llround(o.warmup_epochs * static_cast<double>(steps_per_epoch)));
  if (step < warm) return o.lr * static_cast<double>(step + 1) / static_cast<double>(warm);
  // Fraction of the steps after the warm-up already taken, in [0, 1).
  const double u =
      static_cast<double>(step - warm) /
      static_cast<double>(std::max<std::size_t>(1, total_steps - std::min(warm, total_steps)));
  switch (o.lr_schedule) {
    case LrSchedule::kConstant:
      return o.lr;
    case LrSchedule::kCosine:
      return o.lr * 0.5 * (1.0 + std::cos(M_PI * u));
    case LrSchedule::kStep:
      return o.lr * (u < 0.5 ? 1.0 : u < 0.75 ? 0.1 : 0.01);
  }
  return o.lr;
}

logs::Status write_curve_plots(const std::string& dir, const std::vector<float>& probabilities,
                               const std::vector<int>& labels) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return logs::Status::error("cannot create " + dir + ": " + ec.message());
  const std::filesystem::path d(dir);
  PIVOT_RETURN_IF_ERROR(plot_curve(pr_curve(probabilities, labels), (d / "pr.png").string()));
  return plot_curve(roc_curve(probabilities, labels), (d / "roc.png").string());
}

bool ValidationSplit::is_validation(const Sample& s) const {
  if (!(share > 0)) return false;
  // splitmix64 of the scene id, salted, as a uniform number in [0, 1).
  std::uint64_t z = s.scene_id ^ 0x76616c6964617465ull;
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53 < share;
}

double balanced_threshold(const std::vector<float>& probabilities, const std::vector<int>& labels) {
  if (probabilities.size() != labels.size())
    throw std::invalid_argument("balanced_threshold: probabilities and labels differ in length");
  std::vector<std::size_t> order(probabilities.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return probabilities[a] > probabilities[b]; });
  long positives = 0;
  for (int l : labels) positives += l != 0;
  const long negatives = static_cast<long>(labels.size()) - positives;
  if (positives == 0 || negatives == 0) return 0.5;
  double best = -1, threshold = 0.5;
  long tp = 0, fp = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    (labels[order[k]] != 0 ? tp : fp) += 1;
    // All samples down to this probability are predicted positive.
    if (k + 1 < order.size() && probabilities[order[k + 1]] == probabilities[order[k]]) continue;
    const double balanced = 0.5 * (static_cast<double>(tp) / positives +
                                   static_cast<double>(negatives - fp) / negatives);
    if (balanced >= best) {
      best = balanced;
      threshold = probabilities[order[k]];
    }
  }
  return threshold;
}

TrainResult train_model(const std::vector<Sample>& samples, const inference::ModelConfig& config,
                        const TrainOptions& o, std::FILE* progress_out) {
  check_options(o, config);
  const ValidationSplit validation{o.validation_share};
  std::vector<std::size_t> train_ids, validation_ids, test_ids;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (o.split.is_test(samples[i]))
      test_ids.push_back(i);
    else
      (validation.is_validation(samples[i]) ? validation_ids : train_ids).push_back(i);
  }
  if (train_ids.size() < 2 || test_ids.empty() || (o.validation_share > 0 && validation_ids.empty())) {
    const bool validating = o.validation_share > 0;
    throw std::invalid_argument(
        "the splits leave " + std::to_string(train_ids.size()) + " training, " +
        std::to_string(validation_ids.size()) + " validation and " +
        std::to_string(test_ids.size()) + " test samples (need at least 2 training, " +
        (validating ? "1 validation, " : "") + "1 test; scales outside [" +
        std::to_string(o.split.low) + ", " + std::to_string(o.split.high) + "] are held out" +
        (validating ? ", and about " + std::to_string(o.validation_share) +
                          " of the other scenes validate)"
                    : ")"));
  }
  set_up_torch_runtime();
  if (o.threads > 0) torch::set_num_threads(o.threads);
  torch::manual_seed(o.seed);
  std::mt19937_64 rng(o.seed);

  // The test inputs are subsampled once, so every epoch is scored on the same points.
  TrainResult result;
  result.n_train = train_ids.size();
  result.n_validation = validation_ids.size();
  result.n_test = test_ids.size();
  std::vector<NetInput> test_inputs(test_ids.size());
  {
    std::mt19937_64 test_rng(o.seed ^ 0x7e57u);
    for (std::size_t i = 0; i < test_ids.size(); ++i) {
      prepare_input(samples[test_ids[i]], config, test_rng, test_inputs[i]);
      if (o.no_params) test_inputs[i].q.fill(0.0f);
      result.test_labels.push_back(samples[test_ids[i]].label);
    }
  }
  std::vector<NetInput> validation_inputs(validation_ids.size());
  std::vector<int> validation_labels;
  {
    std::mt19937_64 validation_rng(o.seed ^ 0x7a11du);
    for (std::size_t i = 0; i < validation_ids.size(); ++i) {
      prepare_input(samples[validation_ids[i]], config, validation_rng, validation_inputs[i]);
      if (o.no_params) validation_inputs[i].q.fill(0.0f);
      validation_labels.push_back(samples[validation_ids[i]].label);
    }
  }
  std::vector<float> selected_validation;
  double best_loss = std::numeric_limits<double>::infinity();

  PointNet net(config);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(o.lr));
  const std::size_t batch = static_cast<std::size_t>(o.batch);
  // Whole batches only, but at least one (a last batch of one sample would break batch norm).
  const std::size_t batches = std::max<std::size_t>(1, train_ids.size() / batch);
  Progress progress{progress_out, progress_out != nullptr && isatty(fileno(progress_out)) != 0};
  progress.total = static_cast<std::size_t>(o.epochs) * batches * batch;
  const std::size_t total_steps = static_cast<std::size_t>(o.epochs) * batches;
  std::size_t step = 0;
  double lr = o.lr;
  std::vector<NetInput> inputs(batch);
  for (int epoch = 1; epoch <= o.epochs; ++epoch) {
    const Clock::time_point t0 = Clock::now();
    std::shuffle(train_ids.begin(), train_ids.end(), rng);
    net->train();
    std::vector<float> train_p;
    std::vector<int> train_labels;
    double loss_sum = 0;
    for (std::size_t k = 0; k < batches; ++k) {
      const std::size_t count = std::min(batch, train_ids.size() - k * batch);
      for (std::size_t i = 0; i < count; ++i) {
        const Sample& s = samples[train_ids[k * batch + i]];
        prepare_input(s, config, rng, inputs[i]);
        if (o.no_params) inputs[i].q.fill(0.0f);
        train_labels.push_back(s.label);
      }
      const BatchTensors b = make_batch(inputs, 0, count, config);
      const NetOutput out = net->forward(b);
      torch::Tensor loss = torch::binary_cross_entropy_with_logits(out.logit, b.labels);
      loss_sum += loss.item<double>() * static_cast<double>(count);
      if (config.dynamics_head) {
        // Reached-delta regression on positive samples that carry one, each component in units
        // of its typical size (2 cm, 2 cm, 0.2 rad): in metres and radians the squared position
        // errors (~1e-4) would leave the head learning the turn only.
        const torch::Tensor w = b.has_reached * b.labels;
        const torch::Tensor unit = torch::tensor({50.0f, 50.0f, 5.0f}).view({1, 3});
        const torch::Tensor se = ((out.reached_delta - b.reached_delta) * unit).pow(2).mean(1);
        loss = loss + o.dynamics_weight * (se * w).sum() / w.sum().clamp_min(1.0);
      }
      lr = learning_rate(o, step++, total_steps, batches);
      set_learning_rate(adam, lr);
      adam.zero_grad();
      loss.backward();
      adam.step();
      const torch::Tensor p = torch::sigmoid(out.logit.detach());
      train_p.insert(train_p.end(), p.data_ptr<float>(), p.data_ptr<float>() + count);
      progress.done += count;
      progress.step(epoch, o.epochs, k + 1, batches,
                    loss_sum / static_cast<double>(train_p.size()));
    }
    EpochReport r;
    r.epoch = epoch;
    r.lr = lr;
    r.train = compute_metrics(train_p, train_labels);
    r.train.loss = loss_sum / static_cast<double>(train_p.size());
    std::vector<float> test_p = predict(net, test_inputs, config);
    r.test = compute_metrics(test_p, result.test_labels);
    std::vector<float> validation_p;
    if (!validation_inputs.empty()) {
      validation_p = predict(net, validation_inputs, config);
      r.validation = compute_metrics(validation_p, validation_labels);
    }
    // Keep this epoch's model when it validates best (or, without validation, the last).
    if (validation_inputs.empty() || r.validation.loss < best_loss) {
      best_loss = r.validation.loss;
      result.selected_epoch = epoch;
      result.test_probabilities = std::move(test_p);
      selected_validation = std::move(validation_p);
      if (!validation_inputs.empty()) result.weights = export_weights(net, o.version);
    }
    r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    result.epochs.push_back(r);
    progress.epoch_done(r, o.epochs);
  }
  net->eval();
  if (validation_inputs.empty()) result.weights = export_weights(net, o.version);
  if (!validation_inputs.empty())
    result.threshold = balanced_threshold(selected_validation, validation_labels);
  result.test = result.epochs[result.selected_epoch - 1].test;
  result.test_at_threshold =
      compute_metrics(result.test_probabilities, result.test_labels, result.threshold);
  if (!o.plots_dir.empty()) {
    const logs::Status s =
        write_curve_plots(o.plots_dir, result.test_probabilities, result.test_labels);
    if (!s.is_ok()) throw std::runtime_error(s.message());
  }
  if (o.keep_test_inputs) result.test_inputs = std::move(test_inputs);
  return result;
}

}  // namespace pivot::train
