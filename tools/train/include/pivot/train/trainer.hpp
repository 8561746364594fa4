// The training loop of the precondition model (docs/training.md): held-out split by object scale,
// random point subsampling per epoch, BCE-with-logits loss (plus, with the dynamics head, a
// squared-error loss on the reached delta of positive samples), Adam, metrics per epoch with a
// progress line, PR and ROC plots, and export of the batch-norm-folded weights.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "pivot/inference/weights.hpp"
#include "pivot/train/dataset.hpp"
#include "pivot/train/metrics.hpp"
#include "pivot/train/prepare.hpp"

namespace pivot::train {

// How the learning rate moves over the run (per step, after an optional linear warm-up):
// constant; cosine, from --lr down to 0 at the last step; step, ×0.1 at half and again at three
// quarters of the steps after the warm-up.
enum class LrSchedule { kConstant, kCosine, kStep };

// "constant", "cosine", "step".
[[nodiscard]] const char* lr_schedule_name(LrSchedule s);
// Parses a name of lr_schedule_name; an error lists the names.
[[nodiscard]] logs::Status parse_lr_schedule(std::string_view name, LrSchedule* out);

struct TrainOptions {
  int epochs = 20;
  int batch = 32;    // samples per step (>= 2: batch norm needs two)
  double lr = 1e-3;  // Adam learning rate (the peak, with a schedule)
  LrSchedule lr_schedule = LrSchedule::kConstant;
  double warmup_epochs = 0;      // linear warm-up from lr / warm-up steps to lr (may be fractional)
  std::uint64_t seed = 1;        // model initialisation, shuffling, subsampling and dropout
  ScaleSplit split;              // which samples are held out
  // The validation split, taken from the training samples by scene (ValidationSplit): each
  // epoch is scored on it, the epoch of least validation loss is the one exported and reported,
  // and the decision threshold is chosen on it. 0: no validation split (the last epoch is kept
  // and the threshold stays 0.5).
  double validation_share = 0.0;
  std::string plots_dir;         // PR and ROC PNGs of the final test predictions (empty: none)
  int threads = 0;               // torch intra-op threads (0: torch's default)
  // Weight of the reached-delta loss (dynamics head only): the mean squared error of dx, dy, dyaw
  // in units of 2 cm, 2 cm and 0.2 rad, over the successes of the batch.
  double dynamics_weight = 1.0;
  // The No-Params ablation (Table 5): the parameter inputs are zeroed in training and testing, so
  // the network sees the points only and can learn no more than a scene's base rate.
  bool no_params = false;
  bool keep_test_inputs = false;        // return the prepared test inputs (for tests)
  std::string version = "pivot train";  // written into the weight file's config
};

// Which training samples are set apart for validation: a scene's samples all go together, chosen
// by a hash of the scene id (fixed, independent of the training seed), about `share` of the scenes.
struct ValidationSplit {
  double share = 0.0;
  [[nodiscard]] bool is_validation(const Sample& s) const;
};

// The threshold that maximises balanced accuracy (the mean of the true positive and true negative
// rates) over `probabilities`, among their distinct values (a sample is positive at p >= it); the
// lowest such. 0.5 when the labels hold one class only.
[[nodiscard]] double balanced_threshold(const std::vector<float>& probabilities,
                                        const std::vector<int>& labels);

struct EpochReport {
  int epoch = 0;
  BinaryMetrics train;       // from the training-mode forward passes of the epoch
  BinaryMetrics validation;  // eval mode, on the fixed validation subsample (n = 0 without one)
  BinaryMetrics test;        // eval mode, on the fixed test subsample
  double lr = 0;        // learning rate of the epoch's last step
  double seconds = 0;
};

struct TrainResult {
  std::vector<EpochReport> epochs;
  inference::WeightFile weights;  // the exported model (batch norm folded)
  std::size_t n_train = 0, n_validation = 0, n_test = 0;
  // The exported epoch (1-based): the least validation loss, or the last without validation.
  int selected_epoch = 0;
  // The decision threshold chosen on validation at the selected epoch (balanced_threshold), and
  // the test metrics of the selected epoch at 0.5 and at that threshold.
  double threshold = 0.5;
  BinaryMetrics test, test_at_threshold;
  // Eval-mode probabilities of the selected model on the test inputs (each test sample subsampled
  // once with a fixed seed), with their labels; the inputs themselves when keep_test_inputs.
  std::vector<float> test_probabilities;
  std::vector<int> test_labels;
  std::vector<NetInput> test_inputs;
};

// The learning rate of step `step` (0-based) of `total_steps`, with `steps_per_epoch` steps an
// epoch (for the warm-up, given in epochs).
[[nodiscard]] double learning_rate(const TrainOptions& o, std::size_t step, std::size_t total_steps,
                                   std::size_t steps_per_epoch);

// Trains on `samples` (each already passed check_sample) and exports the weights. `config` must
// pass the weight file's config checks. Progress goes to `progress` (null: quiet): a line
// rewritten in place with rate and ETA when it is a terminal, one line per epoch otherwise.
// Throws std::invalid_argument for bad options or config, or when the split leaves no training or
// no test samples (the message says how many of each there were).
[[nodiscard]] TrainResult train_model(const std::vector<Sample>& samples,
                                      const inference::ModelConfig& config,
                                      const TrainOptions& options, std::FILE* progress);

// Writes `dir`/pr.png and `dir`/roc.png from probabilities and labels (the directory is created).
[[nodiscard]] logs::Status write_curve_plots(const std::string& dir,
                                             const std::vector<float>& probabilities,
                                             const std::vector<int>& labels);

}  // namespace pivot::train
