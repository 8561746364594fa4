// Statistics of a generated dataset as the appendix draws them (D.2): the precondition success
// ratio and the mean ADD between subgoal and reached pose (over executions whose precondition
// held) per segment, all data, by object, by parameter type, near a wall or not (Figure 8), and
// the ADD histograms of the same segments (Figure 9); as a text table and as PNG plots.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "pivot/logs/status.hpp"
#include "pivot/sim/datagen.hpp"

namespace pivot::sim {

struct SegmentStats {
  std::uint64_t samples = 0, executed = 0, positives = 0, strict_positives = 0;
  double add_sum = 0;                   // m, over positives
  std::vector<std::uint64_t> add_bins;  // over positives; the last bin also holds larger ADDs
  [[nodiscard]] double success_ratio() const;  // positives / samples (0 without samples)
  [[nodiscard]] double mean_add() const;       // m (0 without positives)
};

// Copyable and movable.
struct DatagenStats {
  double bin_width = 0.001;  // m, of the ADD histograms
  int bins = 30;
  SegmentStats all;
  std::map<std::string, SegmentStats> by_object, by_type, by_wall;
};

// Counts one sample in `all` and in its object's, type's and wall segment ("near a wall",
// "away from walls"); `executed` counts samples whose end is not "rejected".
void add_sample(DatagenStats& stats, const DatagenSample& sample);

// Reads every sample of the datasets (files, or folders of .mcap files: logs::expand_mcap_paths)
// into `out` (fresh, keeping its bin settings).
[[nodiscard]] Status dataset_stats(const std::vector<std::string>& paths, DatagenStats& out);

// One row per segment: samples, executed, success ratio (label and strict label), success over
// the executed, mean ADD in mm.
[[nodiscard]] std::string stats_table(const DatagenStats& stats);

// Writes fig8_all.png, fig8_object.png, fig8_type.png, fig8_wall.png (success ratio across, mean
// ADD up, circle area the segment's share of the samples) and fig9_*.png (ADD histograms of the
// same segments) into `dir` (created), and lists them in `written`. Errors: no samples, the PNG
// writer's.
[[nodiscard]] Status write_stats_plots(const DatagenStats& stats, const std::string& dir,
                                       std::vector<std::string>* written = nullptr);

}  // namespace pivot::sim
