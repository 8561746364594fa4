#include "pivot/sim/datagen_stats.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "pivot/logs/mcap_tools.hpp"
#include "pivot/sim/plot.hpp"

namespace pivot::sim {

namespace {

void count(SegmentStats& s, const DatagenStats& stats, const DatagenSample& x) {
  if (s.add_bins.size() != static_cast<std::size_t>(stats.bins))
    s.add_bins.assign(static_cast<std::size_t>(stats.bins), 0);
  ++s.samples;
  if (x.end != "rejected") ++s.executed;
  s.strict_positives += x.strict_label ? 1 : 0;
  if (!x.label) return;
  ++s.positives;
  s.add_sum += x.add;
  const double bin = std::floor(x.add / stats.bin_width);
  const int b = std::clamp(bin < 0 ? 0 : static_cast<int>(std::min(bin, 1e9)), 0, stats.bins - 1);
  ++s.add_bins[static_cast<std::size_t>(b)];
}

const char* wall_name(bool near) { return near ? "near a wall" : "away from walls"; }

struct Panel {
  const char* file;
  const char* title;
  std::vector<std::pair<std::string, const SegmentStats*>> segments;
};

std::vector<Panel> panels(const DatagenStats& st) {
  std::vector<Panel> out = {{"all", "all data", {{"all", &st.all}}},
                            {"object", "by object", {}},
                            {"type", "by parameter type", {}},
                            {"wall", "near a wall or not", {}}};
  for (const auto& [name, s] : st.by_object) out[1].segments.emplace_back(name, &s);
  for (const auto& [name, s] : st.by_type) out[2].segments.emplace_back(name, &s);
  for (const auto& [name, s] : st.by_wall) out[3].segments.emplace_back(name, &s);
  return out;
}

}  // namespace

double SegmentStats::success_ratio() const {
  return samples ? static_cast<double>(positives) / static_cast<double>(samples) : 0.0;
}

double SegmentStats::mean_add() const {
  return positives ? add_sum / static_cast<double>(positives) : 0.0;
}

void add_sample(DatagenStats& stats, const DatagenSample& x) {
  count(stats.all, stats, x);
  count(stats.by_object[x.object_name.empty() ? "(unnamed)" : x.object_name], stats, x);
  count(stats.by_type[x.parameter_type.empty() ? "(no type)" : x.parameter_type], stats, x);
  count(stats.by_wall[wall_name(x.near_wall)], stats, x);
}

Status dataset_stats(const std::vector<std::string>& paths, DatagenStats& out) {
  DatagenStats fresh;
  fresh.bin_width = out.bin_width;
  fresh.bins = std::max(1, out.bins);
  out = fresh;
  std::vector<std::string> files;
  PIVOT_RETURN_IF_ERROR(logs::expand_mcap_paths(paths, files));
  for (const std::string& f : files) {
    PIVOT_RETURN_IF_ERROR(read_datagen_samples(f, [&](DatagenSample&& s) {
      add_sample(out, s);
      return true;
    }));
  }
  return Status::ok();
}

std::string stats_table(const DatagenStats& st) {
  std::string out;
  char line[160];
  for (const Panel& p : panels(st)) {
    std::snprintf(line, sizeof line, "%-20s %8s %8s %8s %8s %9s %8s\n", p.title, "samples",
                  "executed", "success", "strict", "of exec.", "ADD mm");
    out += line;
    for (const auto& [name, s] : p.segments) {
      std::snprintf(line, sizeof line, "%-20s %8llu %8llu %7.1f%% %7.1f%% %8.1f%% %8.1f\n",
                    name.c_str(), static_cast<unsigned long long>(s->samples),
                    static_cast<unsigned long long>(s->executed), 100 * s->success_ratio(),
                    s->samples ? 100.0 * s->strict_positives / s->samples : 0.0,
                    s->executed ? 100.0 * s->positives / s->executed : 0.0, 1e3 * s->mean_add());
      out += line;
    }
    out += "\n";
  }
  return out;
}

Status write_stats_plots(const DatagenStats& st, const std::string& dir,
                         std::vector<std::string>* written) {
  if (st.all.samples == 0) return Status::error("statistics: the dataset has no samples");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::error("cannot create " + dir + ": " + ec.message());
  const auto path = [&](const std::string& name) {
    return (std::filesystem::path(dir) / name).string();
  };
  for (const Panel& p : panels(st)) {
    ScatterChart fig8;
    fig8.title = std::string("Figure 8: ") + p.title;
    fig8.x_label = "precondition success ratio";
    fig8.y_label = "mean ADD, subgoal to reached (mm), over successes";
    fig8.x_percent = true;
    HistogramChart fig9;
    fig9.title = std::string("Figure 9: ADD over successes, ") + p.title;
    fig9.x_label = "ADD between subgoal and reached pose (mm; the last bin holds the rest)";
    fig9.bin_width = 1e3 * st.bin_width;
    for (const auto& [name, s] : p.segments) {
      const double share = static_cast<double>(s->samples) / static_cast<double>(st.all.samples);
      fig8.points.push_back({s->positives ? name : name + " (no successes)", s->success_ratio(),
                             1e3 * s->mean_add(), share});
      HistogramSeries h;
      h.label = name;
      h.count = static_cast<long>(s->positives);
      h.mean = 1e3 * s->mean_add();
      for (std::uint64_t c : s->add_bins)
        h.fractions.push_back(s->positives ? static_cast<double>(c) / s->positives : 0.0);
      fig9.series.push_back(std::move(h));
    }
    const std::string f8 = path(std::string("fig8_") + p.file + ".png");
    const std::string f9 = path(std::string("fig9_") + p.file + ".png");
    PIVOT_RETURN_IF_ERROR(plot_scatter(fig8, f8));
    PIVOT_RETURN_IF_ERROR(plot_histograms(fig9, f9));
    if (written) written->insert(written->end(), {f8, f9});
  }
  return Status::ok();
}

}  // namespace pivot::sim
