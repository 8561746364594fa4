// The dataset shards round-trip, bad shards give errors naming the problem, the generated dataset
// is deterministic and its labels follow the documented rule (recomputed here from the geometry
// alone), and prepare_input subsamples, centres and groups as the contract says.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "pivot/PreconditionSample.pb.h"
#include "pivot/RunInfo.pb.h"
#include "pivot/inference/sampling.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/datagen.hpp"
#include "pivot/train/dataset.hpp"
#include "pivot/train/prepare.hpp"
#include "pivot/train/synthetic.hpp"

namespace pivot::train {
namespace {

std::string scratch(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(PIVOT_TEST_SCRATCH_DIR) / "train";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

SyntheticOptions small(std::uint64_t seed, float noise) {
  SyntheticOptions o;
  o.seed = seed;
  o.scenes = 40;
  o.params_per_scene = 10;
  o.label_noise = noise;
  return o;
}

bool same(const Sample& a, const Sample& b) {
  return a.scene_id == b.scene_id && a.object_xyz == b.object_xyz && a.env_xyz == b.env_xyz &&
         a.param == b.param && a.label == b.label && a.has_reached_delta == b.has_reached_delta &&
         (!a.has_reached_delta || a.reached_delta == b.reached_delta) &&
         a.object_scale == b.object_scale && a.object_name == b.object_name;
}

std::string read_error(const std::string& path) {
  const Status s = read_shard(path, [](Sample&&) { return true; });
  return s.is_ok() ? "ok" : s.message();
}

TEST(Dataset, ShardsRoundTripEveryField) {
  std::vector<Sample> samples = make_synthetic_samples(small(3, 0.05f));
  samples[1].has_reached_delta = true;
  samples[1].reached_delta = {0.01f, -0.02f, 0.3f};
  samples[2].object_name = "mustard_bottle";
  samples[2].env_xyz.resize(3 * 7);  // counts other than the generator's
  const std::string path = scratch("roundtrip.mcap");
  ShardWriter w;
  ASSERT_TRUE(w.open(path).is_ok());
  for (const Sample& s : samples) ASSERT_TRUE(w.write(s).is_ok());
  ASSERT_TRUE(w.close().is_ok());
  std::vector<Sample> back;
  const Status st = read_dataset({path, path}, back);
  ASSERT_TRUE(st.is_ok()) << st.message();
  ASSERT_EQ(back.size(), 2 * samples.size());
  for (std::size_t i = 0; i < back.size(); ++i)
    EXPECT_TRUE(same(back[i], samples[i % samples.size()])) << i;
  // Streaming stops when the callback says so.
  int seen = 0;
  ASSERT_TRUE(read_shard(path, [&](Sample&&) { return ++seen < 5; }).is_ok());
  EXPECT_EQ(seen, 5);
}

TEST(Dataset, WriterRefusesBadSamples) {
  ShardWriter w;
  ASSERT_TRUE(w.open(scratch("refuse.mcap")).is_ok());
  Sample s = make_synthetic_samples(small(1, 0.0f))[0];
  Sample bad = s;
  bad.object_xyz.pop_back();
  EXPECT_EQ(w.write(bad).message(), "sample 0: object_xyz has 1199 floats, not a multiple of 3");
  bad = s;
  bad.env_xyz[4] = NAN;
  EXPECT_EQ(w.write(bad).message(), "sample 0: env_xyz point 1 is not finite");
  bad = s;
  bad.label = 2;
  EXPECT_EQ(w.write(bad).message(), "sample 0: label is 2, not 0 or 1");
  bad = s;
  bad.object_scale[1] = 0.0f;
  EXPECT_NE(w.write(bad).message().find("object_scale[1] is 0"), std::string::npos);
  bad = s;
  bad.object_xyz.clear();
  EXPECT_EQ(w.write(bad).message(), "sample 0: object_xyz is empty");
  EXPECT_TRUE(w.write(s).is_ok());
  EXPECT_EQ(w.written(), 1u);
}

TEST(Dataset, BadShardsNameTheProblem) {
  EXPECT_EQ(read_error(scratch("missing.mcap")), scratch("missing.mcap") + ": no such file");
  {
    std::ofstream(scratch("garbage.mcap")) << std::string(200, 'x');
    EXPECT_NE(read_error(scratch("garbage.mcap")).find(scratch("garbage.mcap") + ": "),
              std::string::npos);
    EXPECT_NE(read_error(scratch("garbage.mcap")).find("magic"), std::string::npos);
  }
  pivot::RunInfo info;
  info.set_command("test");
  {
    logs::Recorder r;
    ASSERT_TRUE(r.open(scratch("other_topic.mcap")).is_ok());
    ASSERT_TRUE(r.write("/run/info", info, 0).is_ok());
    ASSERT_TRUE(r.close().is_ok());
    EXPECT_EQ(read_error(scratch("other_topic.mcap")),
              scratch("other_topic.mcap") + ": no channel on /train/sample");
  }
  {
    logs::Recorder r;
    ASSERT_TRUE(r.open(scratch("wrong_type.mcap")).is_ok());
    ASSERT_TRUE(r.write(kSampleTopic, info, 0).is_ok());
    ASSERT_TRUE(r.close().is_ok());
    EXPECT_EQ(read_error(scratch("wrong_type.mcap")),
              scratch("wrong_type.mcap") +
                  ": channel /train/sample carries pivot.RunInfo, not pivot.PreconditionSample");
  }
  {
    // A well-formed message whose content is wrong (written past the ShardWriter's checks).
    pivot::PreconditionSample m;
    for (int i = 0; i < 9; ++i) m.add_object_xyz(0.1f * i), m.add_env_xyz(0.1f);
    for (int i = 0; i < 3; ++i) m.add_object_scale(1.0f);
    for (int i = 0; i < 11; ++i) m.add_param(0.0f);
    logs::Recorder r;
    ASSERT_TRUE(r.open(scratch("bad_param.mcap")).is_ok());
    ASSERT_TRUE(r.write(kSampleTopic, m, 0).is_ok());
    ASSERT_TRUE(r.close().is_ok());
    EXPECT_EQ(read_error(scratch("bad_param.mcap")),
              scratch("bad_param.mcap") + ": message 0: param has 11 floats, not 12");
  }
  {
    // A good shard cut short: the MCAP reader's own message, prefixed with the path.
    std::vector<std::string> paths;
    ASSERT_TRUE(write_synthetic_dataset(scratch("cut"), small(2, 0.0f), 1, paths).is_ok());
    const auto size = std::filesystem::file_size(paths[0]);
    std::filesystem::copy_file(paths[0], scratch("cut.mcap"),
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file(scratch("cut.mcap"), size / 2);
    const std::string e = read_error(scratch("cut.mcap"));
    EXPECT_EQ(e.rfind(scratch("cut.mcap") + ": ", 0), 0u) << e;
    EXPECT_NE(e, "ok");
  }
}

// The simulator's data generation writes shards the trainer reads: every sample passes its checks
// and carries what the generator stored.
TEST(Dataset, ReadsTheSimulatorsShards) {
  sim::DatagenOptions o;
  o.out_dir = scratch("datagen");
  std::filesystem::remove_all(o.out_dir);
  o.first_seed = 12;
  o.scenes = 1;
  o.scene.params_per_scene = 3;
  sim::DatagenReport report;
  ASSERT_TRUE(sim::generate_dataset(o, report).is_ok());
  ASSERT_EQ(report.shards.size(), 1u);
  const std::string path = report.shards[0].spec.path;
  std::vector<sim::DatagenSample> stored;
  ASSERT_TRUE(sim::read_datagen_samples(
                  path,
                  [&](sim::DatagenSample&& x) {
                    stored.push_back(std::move(x));
                    return true;
                  },
                  true)
                  .is_ok());
  std::vector<Sample> read;
  const Status s = read_dataset({path}, read);
  ASSERT_TRUE(s.is_ok()) << s.message();
  ASSERT_EQ(read.size(), 3u);
  ASSERT_EQ(read.size(), stored.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].scene_id, 12u);
    EXPECT_EQ(read[i].param, stored[i].param);
    EXPECT_EQ(read[i].label, stored[i].label);
    EXPECT_EQ(read[i].object_xyz, stored[i].object_xyz);
    EXPECT_EQ(read[i].env_xyz, stored[i].env_xyz);
    EXPECT_TRUE(read[i].has_reached_delta);
    EXPECT_EQ(read[i].object_name, stored[i].object_name);
    EXPECT_GE(read[i].n_object(), 256);  // enough for the model's 256 without repeats
  }
}

TEST(Synthetic, DeterministicFromTheSeed) {
  const std::vector<Sample> a = make_synthetic_samples(small(7, 0.05f));
  const std::vector<Sample> b = make_synthetic_samples(small(7, 0.05f));
  const std::vector<Sample> c = make_synthetic_samples(small(8, 0.05f));
  ASSERT_EQ(a.size(), 400u);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(same(a[i], b[i]));
  EXPECT_FALSE(same(a[0], c[0]));
  EXPECT_THROW((void)make_synthetic_samples(small(7, 0.5f)), std::invalid_argument);
}

// The contact point in the world, from the contract: q[9..11] + the object points' centroid; and
// relative to the centre of the points' bounding box (the box's centre within the points' 1 mm
// noise), with the box's half sizes from its scale.
struct Contact {
  std::array<float, 3> relative{}, half{};
};
Contact contact_of(const Sample& s) {
  const float base[3] = {0.10f, 0.08f, 0.14f};
  Contact c;
  for (int k = 0; k < 3; ++k) {
    float lo = 1e9f, hi = -1e9f, sum = 0.0f;
    for (int i = 0; i < s.n_object(); ++i) {
      const float v = s.object_xyz[3 * i + k];
      lo = std::min(lo, v), hi = std::max(hi, v), sum += v;
    }
    c.relative[k] = s.param[9 + k] + sum / s.n_object() - 0.5f * (lo + hi);
    c.half[k] = 0.5f * base[k] * s.object_scale[k];
  }
  return c;
}

// The rule recomputed from the sample's geometry only: the box's half sizes from its scale, the
// contact face from the contact point (the axis where it lies at the box's half size; on the
// others it is within 0.8 of it), the wall gap from the object points' largest y.
int label_from_geometry(const Sample& s) {
  const Contact c = contact_of(s);
  int face = -1, axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::fabs(c.relative[k]) / c.half[k] > std::fabs(c.relative[axis]) / c.half[axis]) axis = k;
  face = axis == 2 ? 4 : 2 * axis + (c.relative[axis] < 0 ? 1 : 0);
  EXPECT_GE(face, 0);
  float max_y = -1e9f;
  for (int i = 0; i < s.n_object(); ++i) max_y = std::max(max_y, s.object_xyz[3 * i + 1]);
  const float gap = 0.30f - max_y;  // within the 1 mm point noise of the true gap
  const float n[5][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {0, 0}};
  const float len = std::hypot(s.param[0], s.param[1]);
  const bool from_behind = (n[face][0] * s.param[0] + n[face][1] * s.param[1]) / len <= -0.5f;
  return from_behind && s.param[1] <= gap ? 1 : 0;
}

// The contact point follows the contract (relative to the object points' centroid): put back in
// the world, it lies on the box's surface, at its half size along one axis to within the points'
// noise (a contact relative to the box's centre would be off by the centroid's 5–9 mm offset).
TEST(Synthetic, TheContactPointIsRelativeToTheObjectPointsCentroid) {
  for (const Sample& s : make_synthetic_samples(small(9, 0.0f))) {
    const Contact c = contact_of(s);
    float most = 0.0f;
    int axis = 0;
    for (int k = 0; k < 3; ++k) {
      const float r = std::fabs(c.relative[k]) / c.half[k];
      if (r > most) most = r, axis = k;
    }
    EXPECT_NEAR(std::fabs(c.relative[axis]), c.half[axis], 0.003f) << "axis " << axis;
  }
}

TEST(Synthetic, LabelsFollowTheRuleAndNoiseFlipsTheStatedFraction) {
  const std::vector<Sample> clean = make_synthetic_samples(small(5, 0.0f));
  SyntheticOptions noisy_options = small(5, 0.2f);
  noisy_options.scenes = 400;
  const std::vector<Sample> noisy = make_synthetic_samples(noisy_options);
  int positives = 0;
  for (const Sample& s : clean) {
    EXPECT_EQ(s.label, label_from_geometry(s));
    positives += s.label;
  }
  // Both classes are well represented.
  EXPECT_GT(positives, 0.3 * clean.size());
  EXPECT_LT(positives, 0.7 * clean.size());
  // Same geometry with noise: the labels differ where flipped, at about the stated rate.
  int flipped = 0;
  for (std::size_t i = 0; i < noisy.size(); ++i) {
    ASSERT_EQ(noisy[i].param, i < clean.size() ? clean[i].param : noisy[i].param);
    flipped += noisy[i].label != label_from_geometry(noisy[i]);
  }
  const double rate = static_cast<double>(flipped) / noisy.size();
  EXPECT_NEAR(rate, 0.2, 4 * std::sqrt(0.2 * 0.8 / noisy.size()));
}

TEST(Prepare, SubsamplesCentresAndGroupsAsTheContractSays) {
  const inference::ModelConfig config;  // 256 + 256 points, SA1 128 × 32, SA2 32 × 32
  Sample s = make_synthetic_samples(small(4, 0.0f))[0];
  s.env_xyz.resize(3 * 100);  // fewer environment points than the network takes
  std::mt19937_64 rng(9);
  NetInput in;
  prepare_input(s, config, rng, in);
  ASSERT_EQ(in.xyz.size(), 512u * 3);
  double c[3] = {0, 0, 0};
  for (int i = 0; i < 256; ++i)
    for (int k = 0; k < 3; ++k) c[k] += in.xyz[3 * i + k] / 256.0;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], 0.0, 1e-6);
  // The prepared points are the sample's shifted by one constant (the centroid): find the shift
  // from the first prepared point, then check object points are distinct sample points (400 to pick
  // from) and that all 100 environment points are there.
  auto find = [](const std::vector<float>& pts, const float* p, const double* shift) {
    for (std::size_t i = 0; i < pts.size() / 3; ++i) {
      bool eq = true;
      for (int k = 0; k < 3; ++k) eq = eq && std::fabs(pts[3 * i + k] - (p[k] + shift[k])) < 1e-6;
      if (eq) return static_cast<int>(i);
    }
    return -1;
  };
  double shift[3] = {0, 0, 0};
  std::set<int> chosen;
  for (int i = 0; i < s.n_object() && chosen.size() < 256; ++i) {
    for (int k = 0; k < 3; ++k) shift[k] = s.object_xyz[3 * i + k] - in.xyz[k];
    chosen.clear();
    for (int j = 0; j < 256; ++j) {
      const int hit = find(s.object_xyz, &in.xyz[3 * j], shift);
      if (hit < 0) break;
      chosen.insert(hit);
    }
  }
  EXPECT_EQ(chosen.size(), 256u) << "the prepared object points are not a shifted subset";
  std::set<int> env;
  for (int j = 256; j < 512; ++j) {
    const int e = find(s.env_xyz, &in.xyz[3 * j], shift);
    ASSERT_GE(e, 0);
    env.insert(e);
  }
  EXPECT_EQ(env.size(), 100u);
  // Indices are exactly the engine's FPS and ball query on the prepared points.
  std::vector<int> c1(128), g1(128 * 32);
  inference::farthest_point_sample(in.xyz.data(), 512, 128, c1.data());
  inference::ball_query(in.xyz.data(), 512, c1.data(), 128, 0.08f, 32, g1.data());
  EXPECT_EQ(in.sa1_centroids, c1);
  EXPECT_EQ(in.sa1_groups, g1);
  EXPECT_EQ(in.sa2_centroids.size(), 32u);
  EXPECT_EQ(in.sa2_groups.size(), 32u * 32u);
  for (int g : in.sa2_groups) EXPECT_TRUE(g >= 0 && g < 128);
  EXPECT_EQ(in.q, s.param);
}

}  // namespace
}  // namespace pivot::train
