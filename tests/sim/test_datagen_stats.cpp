// Dataset statistics (Figures 8 and 9) from samples whose counts are known by construction.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "pivot/sim/datagen_stats.hpp"
#include "pivot/sim/png.hpp"

namespace pivot::sim {
namespace {

DatagenSample sample(const std::string& object, const std::string& type, bool near, int label,
                     double add, const std::string& end = "stalled") {
  DatagenSample s;
  s.object_name = object;
  s.parameter_type = type;
  s.near_wall = near;
  s.label = label;
  s.strict_label = label;
  s.add = add;
  s.end = end;
  return s;
}

TEST(DatagenStats, SegmentsCountSuccessesAndAddOverSuccesses) {
  DatagenStats st;
  st.bin_width = 0.002;
  st.bins = 5;
  add_sample(st, sample("sugar_box", "front-push", true, 1, 0.001));
  add_sample(st, sample("sugar_box", "front-push", false, 1, 0.005));
  add_sample(st, sample("sugar_box", "top-pivot", false, 0, 0.5));
  add_sample(st, sample("foam_brick", "front-push", false, 1, 0.05));  // past the last bin
  add_sample(st, sample("foam_brick", "side-slide", true, 0, 0.0, "rejected"));
  EXPECT_EQ(st.all.samples, 5u);
  EXPECT_EQ(st.all.executed, 4u);
  EXPECT_EQ(st.all.positives, 3u);
  EXPECT_DOUBLE_EQ(st.all.success_ratio(), 0.6);
  EXPECT_NEAR(st.all.mean_add(), (0.001 + 0.005 + 0.05) / 3, 1e-12);  // failures do not count
  EXPECT_EQ(st.all.add_bins, (std::vector<std::uint64_t>{1, 0, 1, 0, 1}));
  EXPECT_EQ(st.by_object.at("sugar_box").samples, 3u);
  EXPECT_EQ(st.by_object.at("foam_brick").positives, 1u);
  EXPECT_EQ(st.by_type.at("front-push").positives, 3u);
  EXPECT_EQ(st.by_type.at("top-pivot").mean_add(), 0.0);
  EXPECT_EQ(st.by_wall.at("near a wall").samples, 2u);
  EXPECT_EQ(st.by_wall.at("away from walls").positives, 2u);

  const std::string table = stats_table(st);
  EXPECT_NE(table.find("front-push"), std::string::npos);
  EXPECT_NE(table.find("near a wall"), std::string::npos);
  // The "all" row: 5 samples, 4 executed, 60% success, 75% of the executed, mean ADD 18.7 mm.
  const std::size_t row = table.find("\nall ");
  ASSERT_NE(row, std::string::npos) << table;
  const std::string all = table.substr(row + 1, table.find('\n', row + 1) - row - 1);
  char want[160];
  std::snprintf(want, sizeof want, "%-20s %8d %8d %7.1f%% %7.1f%% %8.1f%% %8.1f", "all", 5, 4, 60.0,
                60.0, 75.0, 18.7);
  EXPECT_EQ(all, want);

  const std::string dir = std::string(PIVOT_TEST_SCRATCH_DIR) + "/datagen_stats";
  std::filesystem::remove_all(dir);
  std::vector<std::string> written;
  ASSERT_TRUE(write_stats_plots(st, dir, &written).is_ok());
  ASSERT_EQ(written.size(), 8u);
  for (const std::string& f : written) {
    RgbaImage img;
    ASSERT_TRUE(read_png(f, img).is_ok()) << f;
    EXPECT_GT(img.width, 0);
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/fig8_type.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/fig9_wall.png"));
  EXPECT_EQ(write_stats_plots(DatagenStats{}, dir).message(),
            "statistics: the dataset has no samples");
}

TEST(DatagenStats, ReadErrorsNameTheFile) {
  const std::string dir = std::string(PIVOT_TEST_SCRATCH_DIR) + "/datagen_paths";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/a.mcap") << "not a log";
  DatagenStats st;
  const Status s = dataset_stats({dir + "/a.mcap"}, st);
  EXPECT_EQ(s.message().rfind(dir + "/a.mcap: ", 0), 0u) << s.message();
  EXPECT_EQ(dataset_stats({dir + "/none"}, st).message(), dir + "/none: no such file or folder");
}

}  // namespace
}  // namespace pivot::sim
