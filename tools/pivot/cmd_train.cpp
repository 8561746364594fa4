// `pivot train DATASET... --out MODEL.pvw`: trains the precondition model on MCAP shards (files or
// directories of *.mcap) and exports the weight file; `pivot train --make-dataset DIR` writes the
// generated dataset with a learnable rule (docs/training.md); `pivot train --evaluate MODEL.pvw
// DATASET...` scores every sample of the shards with the in-process engine and prints the metrics.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>

#include "commands.hpp"
#include "pivot/inference/engine.hpp"
#include "pivot/train/dataset.hpp"
#include "pivot/train/metrics.hpp"
#include "pivot/train/prepare.hpp"
#include "pivot/train/synthetic.hpp"
#include "pivot/train/trainer.hpp"

namespace pivot::tools {

namespace {

struct TrainArgs {
  std::vector<std::string> datasets;
  std::string out;
  std::string config;  // JSON text or a file holding it; empty: the contract's defaults
  std::string plots_dir;
  std::string make_dataset;
  std::string evaluate;     // a weight file to score the datasets with, instead of training
  std::string compare_isa;  // --evaluate: also score with this kernel path and compare
  train::TrainOptions options;
  train::SyntheticOptions synthetic;
  int shards = 4;
  std::string lr_schedule = "constant";
};

void check(const logs::Status& s, const std::string& what) {
  if (!s.is_ok()) throw CommandError(what + ": " + s.message());
}

// Files as given; directories expand to their *.mcap files in name order.
std::vector<std::string> shard_paths(const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (const std::string& a : args) {
    if (!std::filesystem::is_directory(a)) {
      out.push_back(a);
      continue;
    }
    std::vector<std::string> in_dir;
    for (const auto& e : std::filesystem::directory_iterator(a)) {
      if (e.is_regular_file() && e.path().extension() == ".mcap")
        in_dir.push_back(e.path().string());
    }
    if (in_dir.empty()) throw CommandError("dataset directory " + a + " has no .mcap shards");
    std::sort(in_dir.begin(), in_dir.end());
    out.insert(out.end(), in_dir.begin(), in_dir.end());
  }
  return out;
}

inference::ModelConfig read_config(const std::string& arg) {
  inference::ModelConfig config;
  if (arg.empty()) return config;
  std::string text = arg;
  if (arg.find('{') == std::string::npos) {
    std::ifstream f(arg);
    if (!f) throw CommandError("cannot open config file " + arg);
    std::stringstream ss;
    ss << f.rdbuf();
    text = ss.str();
  }
  check(inference::config_from_json(text, &config), "--config");
  return config;
}

void make_dataset(const TrainArgs& a) {
  std::vector<std::string> paths;
  check(train::write_synthetic_dataset(a.make_dataset, a.synthetic, a.shards, paths),
        "--make-dataset " + a.make_dataset);
  std::printf("wrote %d scenes x %d parameters in %zu shards under %s\n", a.synthetic.scenes,
              a.synthetic.params_per_scene, paths.size(), a.make_dataset.c_str());
}

// Scores every sample with the runtime engine (the fp32 path this CPU runs best), each sample's
// points subsampled and centred as training does (seeded by --seed), and prints the metrics at
// 0.5, the balanced accuracy, the ROC area and what the trivial classifier gets on the same labels.
void evaluate(const TrainArgs& a) {
  if (a.datasets.empty()) throw CommandError("--evaluate: no dataset shards given");
  std::shared_ptr<const inference::Model> model;
  check(inference::Model::load(a.evaluate, &model), "--evaluate " + a.evaluate);
  const inference::ModelConfig& config = model->config();
  std::vector<train::Sample> samples;
  check(train::read_dataset(shard_paths(a.datasets), samples), "reading the dataset");
  if (samples.empty()) throw CommandError("--evaluate: the shards hold no samples");
  inference::EngineOptions eo;
  eo.threads = std::max(1, a.options.threads);
  eo.max_batch = 64;
  std::unique_ptr<inference::Engine> engine, other;
  check(inference::Engine::create(model, eo, &engine), "the engine");
  if (!a.compare_isa.empty()) {
    inference::EngineOptions oo = eo;
    check(inference::parse_isa(a.compare_isa, &oo.isa), "--compare-isa");
    check(inference::Engine::create(model, oo, &other), "--compare-isa " + a.compare_isa);
  }
  std::vector<float> other_p(other ? samples.size() : 0);
  const int no = config.n_object_points, ne = config.n_env_points, dq = config.param_dim;
  std::vector<float> object(static_cast<std::size_t>(eo.max_batch) * no * 3);
  std::vector<float> env(static_cast<std::size_t>(eo.max_batch) * ne * 3);
  std::vector<float> params(static_cast<std::size_t>(eo.max_batch) * dq, 0.0f);
  std::vector<float> probabilities(samples.size());
  std::vector<float> dynamics(config.dynamics_head ? samples.size() * 3 : 0);
  std::vector<int> labels(samples.size());
  std::mt19937_64 rng(a.options.seed);
  train::NetInput in;
  for (std::size_t first = 0; first < samples.size(); first += eo.max_batch) {
    const int n = static_cast<int>(std::min<std::size_t>(eo.max_batch, samples.size() - first));
    for (int k = 0; k < n; ++k) {
      train::prepare_input(samples[first + k], config, rng, in);
      std::copy(in.xyz.begin(), in.xyz.begin() + 3 * no, object.begin() + 3L * no * k);
      std::copy(in.xyz.begin() + 3 * no, in.xyz.begin() + 3 * (no + ne), env.begin() + 3L * ne * k);
      for (int j = 0; j < dq; ++j)
        params[static_cast<std::size_t>(k) * dq + j] = a.options.no_params ? 0.0f : in.q[j];
      labels[first + k] = samples[first + k].label;
    }
    check(engine->score_samples(object.data(), env.data(), params.data(), n,
                                probabilities.data() + first, nullptr,
                                config.dynamics_head ? dynamics.data() + 3 * first : nullptr),
          "scoring samples " + std::to_string(first) + ".." + std::to_string(first + n - 1));
    if (other)
      check(
          other->score_samples(object.data(), env.data(), params.data(), n, other_p.data() + first),
          "--compare-isa: scoring samples " + std::to_string(first));
  }
  const train::BinaryMetrics m = train::compute_metrics(probabilities, labels, 0.5);
  const double positives = static_cast<double>(m.tp + m.fn) / m.n;
  const double tpr = m.tp + m.fn > 0 ? static_cast<double>(m.tp) / (m.tp + m.fn) : 0.0;
  const double tnr = m.tn + m.fp > 0 ? static_cast<double>(m.tn) / (m.tn + m.fp) : 0.0;
  const double auc = train::area_under(train::roc_curve(probabilities, labels));
  std::printf(
      "%s on %ld samples (%.1f%% positive): accuracy %.4f precision %.4f recall %.4f "
      "loss %.4f at 0.5; balanced accuracy %.4f; ROC area %.4f; the trivial classifier "
      "(always the majority class) scores accuracy %.4f\n",
      a.evaluate.c_str(), m.n, 100 * positives, m.accuracy, m.precision, m.recall, m.loss,
      0.5 * (tpr + tnr), auc, std::max(positives, 1 - positives));
  if (other) {
    std::vector<double> diff(samples.size());
    long flips = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      diff[i] = std::abs(static_cast<double>(other_p[i]) - probabilities[i]);
      flips += (other_p[i] >= 0.5f) != (probabilities[i] >= 0.5f);
    }
    std::sort(diff.begin(), diff.end());
    const auto at = [&](double q) {
      return diff[std::min(diff.size() - 1, static_cast<std::size_t>(q * diff.size()))];
    };
    std::printf(
        "%s against %s: |p difference| median %.2e, 99th percentile %.2e, largest %.2e; "
        "%ld of %zu decisions at 0.5 differ\n",
        inference::isa_name(other->isa()), inference::isa_name(engine->isa()), at(0.5), at(0.99),
        diff.back(), flips, samples.size());
  }
  if (!config.dynamics_head) return;
  // The dynamics head against using the subgoal itself, over the successes (their reached pose is
  // what the planner's successor stands for), as ADDs of the sample's points placed at the subgoal.
  std::vector<double> add_subgoal, add_head;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const train::Sample& s = samples[i];
    if (s.label != 1 || !s.has_reached_delta) continue;
    const std::vector<float> points = train::points_at_subgoal(s.object_xyz, s.param);
    const std::array<float, 3> predicted = {dynamics[3 * i], dynamics[3 * i + 1],
                                            dynamics[3 * i + 2]};
    double d0 = 0, d1 = 0;
    check(train::planar_delta_add(points, s.reached_delta, {0, 0, 0}, &d0),
          "sample " + std::to_string(i));
    check(train::planar_delta_add(points, s.reached_delta, predicted, &d1),
          "sample " + std::to_string(i));
    add_subgoal.push_back(d0);
    add_head.push_back(d1);
  }
  if (add_subgoal.empty()) {
    std::printf("dynamics head: no successes to measure it on\n");
    return;
  }
  const auto mean = [](const std::vector<double>& v) {
    double t = 0;
    for (double x : v) t += x;
    return t / static_cast<double>(v.size());
  };
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::printf(
      "dynamics head on the %zu successes: planar ADD of the subgoal %.2f mm mean, %.2f mm "
      "median; of the subgoal corrected by the head %.2f mm mean, %.2f mm median\n",
      add_subgoal.size(), 1e3 * mean(add_subgoal), 1e3 * median(add_subgoal), 1e3 * mean(add_head),
      1e3 * median(add_head));
}

void run(TrainArgs& a) {
  if (!a.make_dataset.empty()) return make_dataset(a);
  if (!a.evaluate.empty()) return evaluate(a);
  if (a.datasets.empty()) throw CommandError("no dataset shards given (or use --make-dataset DIR)");
  if (a.out.empty()) throw CommandError("--out MODEL.pvw is required for training");
  const inference::ModelConfig config = read_config(a.config);
  std::vector<train::Sample> samples;
  check(train::read_dataset(shard_paths(a.datasets), samples), "reading the dataset");
  std::printf("read %zu samples\n", samples.size());
  check(train::parse_lr_schedule(a.lr_schedule, &a.options.lr_schedule), "--lr-schedule");
  a.options.plots_dir = a.plots_dir;
  a.options.version = "pivot train seed " + std::to_string(a.options.seed);
  train::TrainResult r;
  try {
    r = train::train_model(samples, config, a.options, stderr);
  } catch (const std::invalid_argument& e) {
    throw CommandError(e.what());
  } catch (const std::runtime_error& e) {
    throw CommandError(e.what());
  }
  check(inference::save_weights(r.weights, a.out), "writing the model");
  const train::BinaryMetrics& m = r.test;
  if (r.n_validation > 0) {
    const train::BinaryMetrics& v = r.epochs[r.selected_epoch - 1].validation;
    std::printf(
        "%zu training, %zu validation, %zu test samples; epoch %d of %d kept (least validation "
        "loss %.4f, accuracy %.4f); threshold %.4f chosen on validation (balanced accuracy)\n",
        r.n_train, r.n_validation, r.n_test, r.selected_epoch, a.options.epochs, v.loss,
        v.accuracy, r.threshold);
  } else {
    std::printf("%zu training, %zu test samples (no validation split: the last epoch is kept)\n",
                r.n_train, r.n_test);
  }
  std::printf("test at 0.5: accuracy %.4f precision %.4f recall %.4f loss %.4f\n", m.accuracy,
              m.precision, m.recall, m.loss);
  if (r.n_validation > 0) {
    const train::BinaryMetrics& t = r.test_at_threshold;
    const double t_tpr = t.tp + t.fn > 0 ? static_cast<double>(t.tp) / (t.tp + t.fn) : 0.0;
    const double t_tnr = t.tn + t.fp > 0 ? static_cast<double>(t.tn) / (t.tn + t.fp) : 0.0;
    std::printf(
        "test at the threshold %.4f: accuracy %.4f precision %.4f recall %.4f balanced accuracy "
        "%.4f\n",
        r.threshold, t.accuracy, t.precision, t.recall, 0.5 * (t_tpr + t_tnr));
  }
  // Beside them, what a classifier that ignores its input gets on the same test set.
  const double positives = m.n > 0 ? static_cast<double>(m.tp + m.fn) / m.n : 0.0;
  const double tpr = m.tp + m.fn > 0 ? static_cast<double>(m.tp) / (m.tp + m.fn) : 0.0;
  const double tnr = m.tn + m.fp > 0 ? static_cast<double>(m.tn) / (m.tn + m.fp) : 0.0;
  std::printf(
      "test: balanced accuracy %.4f; positives %.1f%%, so the trivial classifier (always the "
      "majority class) scores accuracy %.4f\n",
      0.5 * (tpr + tnr), 100 * positives, std::max(positives, 1 - positives));
  std::printf("wrote %s%s%s\n", a.out.c_str(), a.plots_dir.empty() ? "" : " and plots in ",
              a.plots_dir.c_str());
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* c = app.add_subcommand(
      "train", "Train the precondition model on MCAP dataset shards and export a .pvw weight file");
  c->add_option("datasets", args->datasets, "Dataset shards (.mcap files or directories of them)");
  c->add_option("--out", args->out, "Weight file to write (MODEL.pvw)");
  c->add_option("--epochs", args->options.epochs, "Training epochs")->capture_default_str();
  c->add_option("--batch", args->options.batch, "Samples per step")->capture_default_str();
  c->add_option("--lr", args->options.lr, "Adam learning rate (the peak, with a schedule)")
      ->capture_default_str();
  c->add_option("--lr-schedule", args->lr_schedule,
                "Learning rate over the run: constant, cosine (to 0 at the last step) or step "
                "(x0.1 at 1/2 and again at 3/4 of the steps)")
      ->capture_default_str();
  c->add_option("--warmup-epochs", args->options.warmup_epochs,
                "Linear learning-rate warm-up before the schedule, in epochs (may be fractional)")
      ->capture_default_str();
  c->add_option("--seed", args->options.seed, "Seed of initialisation, shuffling, subsampling")
      ->capture_default_str();
  c->add_option("--config", args->config,
                "Model config: JSON text or a JSON file (docs/inference.md); default widths if "
                "not given");
  c->add_option("--plots-dir", args->plots_dir, "Directory for pr.png and roc.png");
  c->add_option("--threads", args->options.threads, "Torch threads (0: torch's default)")
      ->capture_default_str();
  c->add_option("--test-scale-low", args->options.split.low,
                "Objects with any axis scale below this are held out")
      ->capture_default_str();
  c->add_option("--test-scale-high", args->options.split.high,
                "Objects with any axis scale above this are held out")
      ->capture_default_str();
  args->options.validation_share = 0.1;
  c->add_option("--validation-share", args->options.validation_share,
                "Share of the training scenes set apart to choose the epoch and the threshold "
                "(0: none, keep the last epoch)")
      ->capture_default_str();
  c->add_option("--dynamics-weight", args->options.dynamics_weight,
                "weight of the dynamics head's loss (models with dynamics_head) beside the "
                "precondition's cross-entropy")
      ->capture_default_str();
  c->add_flag("--no-params", args->options.no_params,
              "The No-Params ablation: train and test with the parameter inputs zeroed");
  c->add_option("--compare-isa", args->compare_isa,
                "with --evaluate: also score with this kernel path (ref, avx2, avx512, "
                "avx512bf16, amx) and print how far its probabilities are from the default's");
  c->add_option("--evaluate", args->evaluate,
                "Instead of training, score the datasets' samples with this weight file (the "
                "runtime engine) and print accuracy, precision, recall and ROC area");
  c->add_option("--make-dataset", args->make_dataset,
                "Instead of training, write the generated dataset into this directory");
  c->add_option("--scenes", args->synthetic.scenes, "Generated dataset: scenes")
      ->capture_default_str();
  c->add_option("--params-per-scene", args->synthetic.params_per_scene,
                "Generated dataset: parameters per scene")
      ->capture_default_str();
  c->add_option("--label-noise", args->synthetic.label_noise,
                "Generated dataset: probability a label is flipped")
      ->capture_default_str();
  c->add_option("--shards", args->shards, "Generated dataset: shard count")->capture_default_str();
  c->callback([args] {
    args->synthetic.seed = args->options.seed;
    run(*args);
  });
}

}  // namespace pivot::tools
