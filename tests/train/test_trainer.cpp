// Training a tiny model on the generated dataset learns the rule well above chance, the scale split
// holds out what it says, the exported file reloaded in the engine reproduces torch's probabilities
// (on the held-out inputs and on 1,000 prepared samples) and the metrics computed from the engine's
// probabilities are the trainer's; on the bf16 paths the engine stays within 1e-2 of torch and
// agrees on the decision for at least 99.5% of 1,000 samples. Also: the PR/ROC plots are written,
// the learning-rate schedules, bad options are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>

#include "parity_util.hpp"
#include "pivot/sim/png.hpp"
#include "pivot/train/trainer.hpp"

namespace pivot::train {
namespace {

using testing::engine_probabilities;
using testing::fp32_paths;
using testing::max_abs_difference;
using testing::prepared_inputs;

// Small enough to train in seconds on two cores (about 2.6 MFLOP per sample).
inference::ModelConfig tiny_config() {
  inference::ModelConfig c;
  c.sa1 = {32, 0.08f, 16, {16, 16, 32}};
  c.sa2 = {8, 0.20f, 16, {32, 32, 64}};
  c.sa3_mlp = {64, 64, 128};
  c.head = {64, 32};
  // The contact point relative to each object point: which face it is on is then local to the
  // points near it (docs/training.md), which this budget of epochs needs.
  c.contact_relative = true;
  return c;
}

std::string scratch(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(PIVOT_TEST_SCRATCH_DIR) / "train";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

struct Trained {
  std::vector<Sample> samples;
  TrainOptions options;
  TrainResult result;
};

// The tiny model trained once for this binary (the tests below share it).
const Trained& trained() {
  static const Trained t = [] {
    Trained t;
    SyntheticOptions data;
    data.seed = 4;
    data.scenes = 300;
    data.params_per_scene = 10;
    data.label_noise = 0.05f;  // the best possible accuracy on this data is 0.95
    t.samples = make_synthetic_samples(data);
    TrainOptions& o = t.options;
    o.epochs = 8;
    o.batch = 32;
    o.lr = 2e-3;
    o.seed = 5;
    o.threads = 1;
    o.plots_dir = scratch("plots");
    o.keep_test_inputs = true;
    t.result = train_model(t.samples, tiny_config(), o, stderr);
    return t;
  }();
  return t;
}

// torch's eval-mode probabilities of the exported (folded) model on `inputs`.
std::vector<float> folded_probabilities(const inference::WeightFile& w,
                                        const std::vector<NetInput>& inputs) {
  torch::NoGradGuard no_grad;
  std::vector<float> out;
  for (std::size_t first = 0; first < inputs.size(); first += 100) {
    const std::size_t n = std::min<std::size_t>(100, inputs.size() - first);
    const torch::Tensor logit = folded_forward(w, make_batch(inputs, first, n, w.config));
    const torch::Tensor p = torch::sigmoid(logit).contiguous();
    out.insert(out.end(), p.data_ptr<float>(), p.data_ptr<float>() + n);
  }
  return out;
}

TEST(Trainer, LearnsTheGeneratedRuleAndTheEngineReproducesTheExport) {
  const std::vector<Sample>& samples = trained().samples;
  const TrainOptions& o = trained().options;
  const TrainResult& r = trained().result;

  // The split holds out exactly the samples with an axis scale outside [low, high].
  std::size_t held_out = 0;
  for (const Sample& s : samples) {
    bool out = false;
    for (float v : s.object_scale) out = out || v < o.split.low || v > o.split.high;
    held_out += out;
  }
  EXPECT_EQ(r.n_test, held_out);
  EXPECT_EQ(r.n_train + r.n_test, samples.size());
  EXPECT_GT(r.n_test, samples.size() / 20);

  // Learning: the loss falls, and held-out accuracy beats the majority class by a wide margin.
  // (The rule allows 0.95; this budget of 8 epochs on 2,700 samples reaches about 0.73 with the
  // contact relative to the object points' centroid, as the contract has it.)
  ASSERT_EQ(r.epochs.size(), 8u);
  EXPECT_LT(r.epochs.back().train.loss, r.epochs.front().train.loss - 0.05);
  long positives = 0;
  for (int y : r.test_labels) positives += y;
  const double majority = std::max(positives, static_cast<long>(r.test_labels.size()) - positives) /
                          static_cast<double>(r.test_labels.size());
  const BinaryMetrics& final_test = r.epochs.back().test;
  EXPECT_GT(final_test.accuracy, 0.70);
  EXPECT_GT(final_test.accuracy, majority + 0.12);
  EXPECT_LE(final_test.accuracy, 0.95 + 3 * std::sqrt(0.05 * 0.95 / r.n_test));

  // Export, write, reload in the engine: same probabilities, so the same metrics.
  ASSERT_TRUE(inference::save_weights(r.weights, scratch("tiny.pvw")).is_ok());
  inference::WeightFile w;
  ASSERT_TRUE(inference::load_weights(scratch("tiny.pvw"), &w).is_ok());
  for (inference::Isa isa : fp32_paths()) {
    const std::vector<float> p = engine_probabilities(w, isa, r.test_inputs, r.test_inputs.size());
    EXPECT_LT(max_abs_difference(p, r.test_probabilities), 1e-5f) << inference::isa_name(isa);
    const BinaryMetrics m = compute_metrics(p, r.test_labels);
    EXPECT_EQ(m.tp, final_test.tp) << inference::isa_name(isa);
    EXPECT_EQ(m.fp, final_test.fp);
    EXPECT_EQ(m.tn, final_test.tn);
    EXPECT_EQ(m.fn, final_test.fn);
    EXPECT_NEAR(m.loss, final_test.loss, 1e-5);
  }

  // Parity of the trained model on 1,000 further prepared samples (another seed's scenes).
  const std::vector<NetInput> more = prepared_inputs(w.config, 1000, 77);
  const std::vector<float> want = folded_probabilities(w, more);
  for (inference::Isa isa : fp32_paths()) {
    EXPECT_LT(max_abs_difference(engine_probabilities(w, isa, more, more.size()), want), 1e-5f)
        << inference::isa_name(isa);
  }

  // The curves were drawn.
  for (const char* name : {"pr.png", "roc.png"}) {
    sim::RgbaImage img;
    EXPECT_TRUE(sim::read_png((std::filesystem::path(o.plots_dir) / name).string(), img).is_ok());
    EXPECT_EQ(img.width, 512);
  }
}

// The threshold of best balanced accuracy against a brute force over every candidate (each
// distinct probability, and one above them all), on random scores with ties.
TEST(Trainer, BalancedThresholdIsTheBestOfEveryCandidate) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<float> p(200);
    std::vector<int> y(200);
    for (std::size_t i = 0; i < p.size(); ++i) {
      y[i] = std::bernoulli_distribution(0.3)(rng) ? 1 : 0;
      // Quantised to 0.01 so that ties occur; positives score higher on average.
      const double score = std::uniform_real_distribution<double>(0, 1)(rng) + 0.3 * y[i];
      p[i] = static_cast<float>(std::round(std::min(1.0, score) * 100) / 100);
    }
    const auto balanced = [&](double t) {
      const BinaryMetrics m = compute_metrics(p, y, t);
      return 0.5 * (static_cast<double>(m.tp) / (m.tp + m.fn) +
                    static_cast<double>(m.tn) / (m.tn + m.fp));
    };
    double best = balanced(2.0);
    for (float t : p) best = std::max(best, balanced(t));
    const double t = balanced_threshold(p, y);
    EXPECT_NEAR(balanced(t), best, 1e-12) << "trial " << trial;
    EXPECT_NE(std::find(p.begin(), p.end(), static_cast<float>(t)), p.end());
  }
  EXPECT_EQ(balanced_threshold({0.2f, 0.9f}, {1, 1}), 0.5);  // one class only
}

// With a validation split: whole scenes are set apart from the training samples (never from the
// held-out test samples), about the share asked; the epoch of least validation loss is the one
// exported and reported (the engine reproduces its test probabilities, not the last epoch's), and
// the threshold is chosen on validation.
TEST(Trainer, AValidationSplitChoosesTheEpochAndTheThreshold) {
  TrainOptions o = trained().options;
  o.validation_share = 0.2;
  o.epochs = 6;
  o.plots_dir.clear();
  const std::vector<Sample>& samples = trained().samples;
  const ValidationSplit split{o.validation_share};
  std::map<std::uint64_t, int> scenes;  // scene → validation count, or -1 when mixed
  std::map<std::uint64_t, int> sizes;
  std::size_t validation = 0, test = 0;
  for (const Sample& s : samples) {
    ++sizes[s.scene_id];
    if (o.split.is_test(s)) {
      ++test;
      continue;
    }
    const bool v = split.is_validation(s);
    validation += v;
    scenes[s.scene_id] += v;
  }
  int validating = 0;
  for (const auto& [scene, count] : scenes) {
    // Every training-side sample of a scene goes the same way.
    EXPECT_TRUE(count == 0 || count == static_cast<int>(std::count_if(
                                          samples.begin(), samples.end(), [&](const Sample& s) {
                                            return s.scene_id == scene && !o.split.is_test(s);
                                          })))
        << "scene " << scene;
    validating += count > 0;
  }
  // 300 scenes at 0.2: 60 expected, σ ≈ 6.9.
  EXPECT_NEAR(validating, 60, 21);

  const TrainResult r = train_model(samples, tiny_config(), o, nullptr);
  EXPECT_EQ(r.n_validation, validation);
  EXPECT_EQ(r.n_test, test);
  EXPECT_EQ(r.n_train + r.n_validation + r.n_test, samples.size());
  ASSERT_EQ(r.epochs.size(), 6u);
  int best = 1;
  for (const EpochReport& e : r.epochs) {
    EXPECT_EQ(e.validation.n, static_cast<long>(validation));
    if (e.validation.loss < r.epochs[best - 1].validation.loss) best = e.epoch;
  }
  EXPECT_EQ(r.selected_epoch, best);
  EXPECT_EQ(r.test.tp, r.epochs[best - 1].test.tp);
  EXPECT_EQ(r.test.fp, r.epochs[best - 1].test.fp);
  EXPECT_NEAR(r.test.loss, r.epochs[best - 1].test.loss, 1e-12);
  const BinaryMetrics at = compute_metrics(r.test_probabilities, r.test_labels, r.threshold);
  EXPECT_EQ(at.tp, r.test_at_threshold.tp);
  EXPECT_EQ(at.fp, r.test_at_threshold.fp);
  EXPECT_GT(r.threshold, 0.0);
  EXPECT_LT(r.threshold, 1.0);
  // The exported weights are the selected epoch's: the engine gives its test probabilities.
  const std::vector<float> p =
      engine_probabilities(r.weights, inference::Isa::kReference, r.test_inputs,
                           r.test_inputs.size());
  EXPECT_LT(max_abs_difference(p, r.test_probabilities), 1e-5f);
  const BinaryMetrics m = compute_metrics(p, r.test_labels);
  EXPECT_EQ(m.tp, r.test.tp);
  EXPECT_EQ(m.tn, r.test.tn);
}

// The No-Params ablation: the same network and data with the parameter inputs zeroed. The rule
// depends on the parameter, so a model that cannot see it falls well short of one that can, and
// all it is shown of a parameter is zeros.
TEST(Trainer, NoParamsAblationCannotLearnTheParametersRule) {
  TrainOptions o = trained().options;
  o.no_params = true;
  o.plots_dir.clear();
  const TrainResult r = train_model(trained().samples, tiny_config(), o, nullptr);
  ASSERT_FALSE(r.test_inputs.empty());
  for (const NetInput& in : r.test_inputs)
    for (float v : in.q) ASSERT_EQ(v, 0.0f);
  const double with_params = trained().result.epochs.back().test.accuracy;
  EXPECT_LT(r.epochs.back().test.accuracy, with_params - 0.05);
}

// The bf16 paths on the trained model: within 1e-2 of torch's fp32 probabilities, the same
// decision at 0.5 for at least 99.5% of 1,000 prepared samples. A path this CPU lacks is skipped.
class TrainedBf16 : public ::testing::TestWithParam<inference::Isa> {
 protected:
  void SetUp() override {
    if (!inference::isa_available(GetParam()))
      GTEST_SKIP() << inference::isa_name(GetParam()) << " is not available on this CPU";
  }
};

INSTANTIATE_TEST_SUITE_P(Isa, TrainedBf16,
                         ::testing::Values(inference::Isa::kAvx512Bf16, inference::Isa::kAmx),
                         [](const ::testing::TestParamInfo<inference::Isa>& i) {
                           return std::string(inference::isa_name(i.param));
                         });

TEST_P(TrainedBf16, CloseToTorchAndTheSameDecisions) {
  const inference::WeightFile& w = trained().result.weights;
  const std::vector<NetInput> more = prepared_inputs(w.config, 1000, 77);
  const std::vector<float> want = folded_probabilities(w, more);
  const std::vector<float> got = engine_probabilities(w, GetParam(), more, more.size());
  ASSERT_EQ(got.size(), want.size());
  // The trained model's probabilities are spread (the comparison means something).
  int uncertain = 0, agree = 0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    uncertain += want[i] > 0.05f && want[i] < 0.95f;
    agree += (got[i] >= 0.5f) == (want[i] >= 0.5f);
  }
  EXPECT_GT(uncertain, 200);
  const float max_diff = max_abs_difference(got, want);
  EXPECT_LT(max_diff, 1e-2f);
  EXPECT_GE(agree, 995);
  std::printf(
      "%s: max |p - p_torch| %.2e, decisions agree on %d of %zu (%d with 0.05 < p < 0.95)\n",
      inference::isa_name(GetParam()), max_diff, agree, want.size(), uncertain);
}

TEST(Trainer, LearningRateSchedules) {
  TrainOptions o;
  o.lr = 2e-3;
  const std::size_t per_epoch = 10, total = 100;
  for (std::size_t t : {0u, 37u, 99u}) EXPECT_EQ(learning_rate(o, t, total, per_epoch), 2e-3);
  // Cosine: the peak at the first step, half way down at the middle, near 0 at the last.
  o.lr_schedule = LrSchedule::kCosine;
  EXPECT_DOUBLE_EQ(learning_rate(o, 0, total, per_epoch), 2e-3);
  EXPECT_NEAR(learning_rate(o, 50, total, per_epoch), 1e-3, 1e-15);
  EXPECT_NEAR(learning_rate(o, 99, total, per_epoch), 2e-3 * 0.5 * (1 + std::cos(M_PI * 0.99)),
              1e-15);
  for (std::size_t t = 1; t < total; ++t)
    EXPECT_LT(learning_rate(o, t, total, per_epoch), learning_rate(o, t - 1, total, per_epoch));
  // Warm-up of 2 epochs (20 steps): linear to the peak, then the cosine over the other 80.
  o.warmup_epochs = 2;
  EXPECT_DOUBLE_EQ(learning_rate(o, 0, total, per_epoch), 2e-3 / 20);
  EXPECT_DOUBLE_EQ(learning_rate(o, 9, total, per_epoch), 2e-3 * 10 / 20);
  EXPECT_DOUBLE_EQ(learning_rate(o, 19, total, per_epoch), 2e-3);
  EXPECT_DOUBLE_EQ(learning_rate(o, 20, total, per_epoch), 2e-3);
  EXPECT_NEAR(learning_rate(o, 60, total, per_epoch), 1e-3, 1e-15);
  // Step: ×0.1 at half and at three quarters of the steps after the warm-up.
  o.lr_schedule = LrSchedule::kStep;
  EXPECT_DOUBLE_EQ(learning_rate(o, 59, total, per_epoch), 2e-3);
  EXPECT_DOUBLE_EQ(learning_rate(o, 60, total, per_epoch), 2e-4);
  EXPECT_DOUBLE_EQ(learning_rate(o, 79, total, per_epoch), 2e-4);
  EXPECT_DOUBLE_EQ(learning_rate(o, 80, total, per_epoch), 2e-5);
  EXPECT_DOUBLE_EQ(learning_rate(o, 99, total, per_epoch), 2e-5);

  LrSchedule s = LrSchedule::kConstant;
  EXPECT_TRUE(parse_lr_schedule("cosine", &s).is_ok());
  EXPECT_EQ(s, LrSchedule::kCosine);
  const logs::Status bad = parse_lr_schedule("linear", &s);
  EXPECT_EQ(bad.message(),
            "unknown learning-rate schedule \"linear\" (use constant, cosine or step)");
}

TEST(Trainer, ScheduleReachesTheOptimizer) {
  // Two epochs, constant against step (×0.1 from the second epoch on): the first epochs are the
  // same steps at the same rate, the second epochs are not, so the exported weights differ.
  SyntheticOptions data;
  data.scenes = 40;
  const std::vector<Sample> samples = make_synthetic_samples(data);
  TrainOptions o;
  o.epochs = 2;
  o.threads = 1;
  const TrainResult constant = train_model(samples, tiny_config(), o, nullptr);
  o.lr_schedule = LrSchedule::kStep;
  const TrainResult step = train_model(samples, tiny_config(), o, nullptr);
  ASSERT_EQ(step.epochs.size(), 2u);
  EXPECT_DOUBLE_EQ(step.epochs[0].lr, 1e-3);
  EXPECT_DOUBLE_EQ(step.epochs[1].lr, 1e-5);
  EXPECT_EQ(step.epochs[0].train.loss, constant.epochs[0].train.loss);
  EXPECT_EQ(step.epochs[0].test.loss, constant.epochs[0].test.loss);
  EXPECT_NE(step.epochs[1].test.loss, constant.epochs[1].test.loss);
  ASSERT_EQ(step.weights.tensors.size(), constant.weights.tensors.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < step.weights.tensors.size(); ++i)
    differing += step.weights.tensors[i].data != constant.weights.tensors[i].data;
  EXPECT_EQ(differing, step.weights.tensors.size());
}

TEST(Trainer, RefusesBadOptionsAndSplits) {
  SyntheticOptions data;
  data.scenes = 10;
  const std::vector<Sample> samples = make_synthetic_samples(data);
  TrainOptions o;
  o.batch = 1;
  try {
    (void)train_model(samples, tiny_config(), o, nullptr);
    FAIL() << "batch 1 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "batch must be at least 2 (batch norm needs two)");
  }
  o = TrainOptions{};
  o.split.low = 0.0f, o.split.high = 10.0f;  // nothing held out
  try {
    (void)train_model(samples, tiny_config(), o, nullptr);
    FAIL() << "empty test split accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("leave 100 training, 0 validation and 0 test samples"),
              std::string::npos)
        << e.what();
  }
  o = TrainOptions{};
  o.validation_share = 1.0;
  try {
    (void)train_model(samples, tiny_config(), o, nullptr);
    FAIL() << "validation share 1 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "validation share must be in [0, 1)");
  }
  o = TrainOptions{};
  o.epochs = 3;
  o.warmup_epochs = 3;
  try {
    (void)train_model(samples, tiny_config(), o, nullptr);
    FAIL() << "warm-up as long as the run accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "warm-up must be at least 0 and shorter than the run's epochs");
  }
  inference::ModelConfig bad = tiny_config();
  bad.sa2.centroids = 64;  // more than the 32 SA1 centroids
  o = TrainOptions{};
  EXPECT_THROW((void)train_model(samples, bad, o, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace pivot::train
