// Data generation: the labels from their definitions, the parameter encoding of the stored samples
// against the contract (contact relative to the kept object points' centroid), byte-identical
// shards whatever the number of workers, resumption (complete shards skipped, partial and killed
// ones redone, busy ones left, other options refused), and a merged dataset the independent Node
// reader checks against what the shards hold.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <thread>

#include "foxglove/Log.pb.h"
#include "logs/mcap_test_util.hpp"
#include "pivot/PreconditionSample.pb.h"
#include "pivot/RunInfo.pb.h"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/protobuf_json.hpp"
#include "pivot/parameter_encoding.hpp"
#include "pivot/sim/datagen.hpp"
#include "pivot/sim/skill_robot.hpp"

namespace pivot::sim {
namespace {

namespace fs = std::filesystem;

std::string scratch(const std::string& name) {
  const std::string dir = std::string(PIVOT_TEST_SCRATCH_DIR) + "/datagen/" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// Four scenes in two shards, three parameters each: a few seconds.
DatagenOptions small(const std::string& dir) {
  DatagenOptions o;
  o.out_dir = dir;
  o.first_seed = 11;
  o.scenes = 4;
  o.shard_scenes = 2;
  o.scene.params_per_scene = 3;
  o.version = "test";
  return o;
}

std::vector<DatagenSample> samples_of(const std::string& path, bool with_points = true) {
  std::vector<DatagenSample> out;
  const Status s = read_datagen_samples(
      path,
      [&](DatagenSample&& x) {
        out.push_back(std::move(x));
        return true;
      },
      with_points);
  EXPECT_TRUE(s.is_ok()) << s.message();
  return out;
}

TEST(Datagen, LabelsFollowTheirDefinitions) {
  ExecutionResult r;
  r.precondition_satisfied = true;
  r.position_error = 0.015;
  r.rotation_error = 10 * M_PI / 180;
  r.same_stable_pose = true;
  EXPECT_TRUE(label_of(r));
  EXPECT_TRUE(strict_label_of(r));  // the bounds are inclusive
  r.position_error = 0.0151;
  EXPECT_FALSE(strict_label_of(r));
  EXPECT_TRUE(label_of(r));  // the trained label is the executor's, whatever the errors
  r.position_error = 0.001;
  r.rotation_error = 0.175;
  EXPECT_FALSE(strict_label_of(r));
  r.rotation_error = 0.01;
  r.same_stable_pose = false;
  EXPECT_FALSE(strict_label_of(r));
  r.same_stable_pose = true;
  EXPECT_TRUE(strict_label_of(r));
  r.precondition_satisfied = false;
  EXPECT_FALSE(label_of(r));
}

TEST(Datagen, NearAWallMeansWithinTheGapOfASideOrBackWall) {
  // A 5 × 6 × 5 cm box in a shelf with side and back walls, first in the middle of the floor.
  Scene scene;
  ASSERT_TRUE(sample_scene(11, {}, scene).is_ok());
  scene.shelf.variant = ShelfVariant::kBackWall;
  SceneObject& o = scene.objects[0];
  o.shape = ObjectShape::kCuboid;
  o.dimensions = {0.05, 0.06, 0.05};
  const Eigen::Isometry3d X_WS = scene.shelf.X_WS();
  const auto place = [&](double x, double y) { o.X_WO = X_WS * Eigen::Translation3d(x, y, 0.025); };
  place(0, scene.shelf.depth / 2);
  EXPECT_FALSE(object_near_wall(scene));
  // 5 mm from the left wall or the back wall: near; 15 mm: not within 1 cm.
  const double left = -scene.shelf.inner_length / 2 + 0.025, back = scene.shelf.depth - 0.03;
  place(left + 0.005, scene.shelf.depth / 2);
  EXPECT_TRUE(object_near_wall(scene));
  place(left + 0.015, scene.shelf.depth / 2);
  EXPECT_FALSE(object_near_wall(scene));
  place(0, back - 0.005);
  EXPECT_TRUE(object_near_wall(scene));
  place(0, back - 0.015);
  EXPECT_FALSE(object_near_wall(scene));
  EXPECT_TRUE(object_near_wall(scene, 0.02));
}

TEST(Datagen, SamplesEncodeTheEstimateAsTheContractSays) {
  SceneRunOptions o;
  o.params_per_scene = 4;
  SceneRun run;
  std::vector<DatagenSample> samples;
  std::vector<ExecutionResult> results;
  ASSERT_TRUE(run_scene(12, o, run, [&](const SceneRun& r, int k, const ExecutionResult& x) {
                samples.push_back(make_sample(r, k, x));
                results.push_back(x);
              }).is_ok());
  ASSERT_TRUE(run.skipped.empty()) << run.skipped;
  ASSERT_EQ(samples.size(), 4u);
  // The chosen parameters are bench_skill's draw: a shuffle seeded with the scene's seed.
  std::vector<int> order(run.parameters.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::mt19937_64 rng(12);
  std::shuffle(order.begin(), order.end(), rng);
  order.resize(4);
  EXPECT_EQ(run.chosen, order);
  // At most the kept number of points, all of them on the object's side of the cloud.
  EXPECT_LE(run.object_xyz.size(), 3u * 1024);
  EXPECT_LE(run.env_xyz.size(), 3u * 2048);
  const Eigen::Vector3d centroid = centroid_of_points(run.object_xyz);
  EXPECT_LT((centroid - run.object.X_WO.translation()).norm(), 0.05);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const DatagenSample& s = samples[k];
    const HfvcParameter& p = run.parameters[run.chosen[k]];
    EXPECT_EQ(s.scene_id, 12u);
    EXPECT_EQ(s.parameter_index, run.chosen[k]);
    EXPECT_EQ(s.parameter_type, parameter_type_name(p));
    EXPECT_EQ(s.end, execution_end_name(results[k].end));
    EXPECT_EQ(s.label, label_of(results[k]) ? 1 : 0);
    EXPECT_EQ(s.strict_label, strict_label_of(results[k]) ? 1 : 0);
    EXPECT_EQ(s.near_wall, object_near_wall(run.scene));
    EXPECT_EQ(s.add, results[k].add);
    EXPECT_EQ(s.object_name, run.scene.objects[0].name);
    for (int i = 0; i < 3; ++i)
      EXPECT_FLOAT_EQ(s.object_scale[i], static_cast<float>(run.scene.objects[0].scale[i]));
    // q[0..2]: the subgoal's translation from the estimate.
    const Eigen::Vector3d dp = p.subgoal.X_WO.translation() - run.object.X_WO.translation();
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(s.param[i], dp[i], 1e-6);
    // q[9..11] + the centroid of the stored object points is the contact point on the estimate.
    const Eigen::Vector3d p_WC = run.object.X_WO * p.contact.p_OC;
    const Eigen::Vector3d stored_centroid = centroid_of_points(s.object_xyz);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(s.param[9 + i] + stored_centroid[i], p_WC[i], 1e-6);
    // The reached delta is the reached pose in the subgoal's terms.
    const Eigen::Vector3d d = results[k].X_WO_reached.translation() - p.subgoal.X_WO.translation();
    EXPECT_NEAR(s.reached_delta[0], d.x(), 1e-6);
    EXPECT_NEAR(s.reached_delta[1], d.y(), 1e-6);
    // Its turn is read over the symmetries: resting as the subgoal does, a box (whose half turns
    // about the vertical are symmetries) and a lying can turn at most a quarter turn.
    if (compare_object_poses(run.object, p.subgoal.X_WO, results[k].X_WO_reached)
            .same_stable_pose) {
      EXPECT_LE(std::abs(s.reached_delta[2]), M_PI / 2 + 1e-6);
    }
  }
}

TEST(Datagen, BadOptionsAreNamed) {
  std::vector<ShardSpec> specs;
  DatagenOptions o = small("unused");
  o.scenes = 0;
  EXPECT_EQ(plan_shards(o, specs).message(), "datagen: no scenes (the range needs 1 or more)");
  o = small("unused");
  o.shards = {2};
  EXPECT_EQ(plan_shards(o, specs).message(),
            "datagen: shard 2 is past the last one (2 shards of 2 scenes cover 4 scenes)");
  o = small("unused");
  o.scene.params_per_scene = -1;
  EXPECT_EQ(plan_shards(o, specs).message(),
            "datagen: params_per_scene is -1, not 0 (all) or more");
  o = small("unused");
  o.scene.sampler.scale_min = 1.5;
  EXPECT_NE(plan_shards(o, specs).message().find("needs 0 < min <= max"), std::string::npos);
  o = small("unused");
  o.first_seed = kMaxSeed;
  EXPECT_NE(plan_shards(o, specs).message().find("do not fit the log time"), std::string::npos);
  o = small("out");
  o.scenes = 5;
  o.shards = {2, 0, 2};
  ASSERT_TRUE(plan_shards(o, specs).is_ok());
  ASSERT_EQ(specs.size(), 2u);
  EXPECT_EQ(specs[0].path, "out/seeds-000000000011-000000000012.mcap");
  EXPECT_EQ(specs[1].first_seed, 15u);
  EXPECT_EQ(specs[1].end_seed, 16u);  // the last shard holds what is left
}

// The reference dataset of `small`, written once by one process.
const std::string& reference_dir() {
  static const std::string dir = [] {
    const std::string d = scratch("reference");
    DatagenReport report;
    const Status s = generate_dataset(small(d), report);
    EXPECT_TRUE(s.is_ok()) << s.message();
    return d;
  }();
  return dir;
}

TEST(Datagen, ShardsAreByteIdenticalWhateverTheWorkers) {
  const std::string one = reference_dir(), two = scratch("two_workers");
  DatagenOptions o = small(two);
  o.workers = 2;
  DatagenReport report;
  std::vector<DatagenProgress> progress;
  const Status s =
      generate_dataset(o, report, [&](const DatagenProgress& p) { progress.push_back(p); });
  ASSERT_TRUE(s.is_ok()) << s.message();
  ASSERT_EQ(report.shards.size(), 2u);
  for (const ShardResult& r : report.shards) {
    EXPECT_EQ(r.state, ShardResult::State::kWritten);
    const std::string name = fs::path(r.spec.path).filename();
    EXPECT_EQ(bytes_of(r.spec.path), bytes_of(one + "/" + name)) << name;
    EXPECT_TRUE(logs::validate_mcap(r.spec.path).is_ok());
    EXPECT_FALSE(fs::exists(r.spec.path + ".tmp"));
  }
  EXPECT_EQ(report.scenes, 4u);
  EXPECT_EQ(report.samples + 3 * report.skipped_scenes, 12u);
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.back().scenes_done, 4u);
  EXPECT_EQ(progress.back().shards_done, 2u);
  EXPECT_EQ(progress.back().samples, report.samples);
  // The shards hold the report's counts, and labels of both kinds.
  std::uint64_t samples = 0, positives = 0;
  for (const ShardResult& r : report.shards)
    for (const DatagenSample& x : samples_of(r.spec.path, false)) {
      ++samples;
      positives += static_cast<std::uint64_t>(x.label);
    }
  EXPECT_EQ(samples, report.samples);
  EXPECT_EQ(positives, report.positives);
}

TEST(Datagen, FinishedShardsAreSkippedAndDamagedOnesRedone) {
  const std::string dir = scratch("resume");
  for (const auto& e : fs::directory_iterator(reference_dir())) fs::copy(e.path(), dir);
  DatagenOptions o = small(dir);
  std::vector<ShardSpec> specs;
  ASSERT_TRUE(plan_shards(o, specs).is_ok());
  const std::string first = specs[0].path, second = specs[1].path;
  const std::string want_first = bytes_of(first), want_second = bytes_of(second);
  // The second shard truncated (a complete name never holds a partial file, but a disk can
  // damage one), the first left alone: the first is skipped, the second redone.
  fs::resize_file(second, fs::file_size(second) / 2);
  const auto first_time = fs::last_write_time(first);
  DatagenReport report;
  ASSERT_TRUE(generate_dataset(o, report).is_ok());
  EXPECT_EQ(report.shards[0].state, ShardResult::State::kAlreadyComplete);
  EXPECT_EQ(report.shards[1].state, ShardResult::State::kWritten);
  EXPECT_NE(report.shards[1].note.find("redone: the shard was invalid"), std::string::npos)
      << report.shards[1].note;
  EXPECT_EQ(fs::last_write_time(first), first_time);
  EXPECT_EQ(bytes_of(second), want_second);
  // The skipped shard still counts in the report, from its closing record.
  EXPECT_EQ(report.shards[0].samples, samples_of(first, false).size());

  // A partial .tmp left by a killed writer: redone, never counted as done.
  fs::remove(first);
  {
    std::ofstream(first + ".tmp", std::ios::binary) << want_first.substr(0, want_first.size() / 3);
  }
  ASSERT_TRUE(generate_dataset(o, report).is_ok());
  EXPECT_EQ(report.shards[0].state, ShardResult::State::kWritten);
  EXPECT_NE(report.shards[0].note.find("partial shard left by a stopped writer"),
            std::string::npos);
  EXPECT_EQ(bytes_of(first), want_first);
  EXPECT_FALSE(fs::exists(first + ".tmp"));

  // A shard some other process is writing (it holds the lock) is left alone.
  fs::remove(first);
  const int fd = ::open((first + ".tmp").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  ShardResult busy;
  ASSERT_TRUE(write_shard(o, specs[0], busy).is_ok());
  EXPECT_EQ(busy.state, ShardResult::State::kBusy);
  EXPECT_FALSE(fs::exists(first));
  ::close(fd);

  // Other options never overwrite a finished shard.
  DatagenOptions other = o;
  other.scene.params_per_scene = 2;
  ShardResult refused;
  const Status s = write_shard(other, specs[1], refused);
  EXPECT_EQ(s.message(), second +
                             " was made with params_per_scene = 3, not 2; use the same options "
                             "or another output folder");
  EXPECT_EQ(bytes_of(second), want_second);
}

TEST(Datagen, AShardErrorIsReportedWithItsIndexByOneProcessOrMany) {
  const std::string dir = scratch("refused");
  for (const auto& e : fs::directory_iterator(reference_dir())) fs::copy(e.path(), dir);
  for (int workers : {1, 2}) {
    DatagenOptions o = small(dir);
    o.scene.params_per_scene = 2;
    o.workers = workers;
    DatagenReport report;
    const Status s = generate_dataset(o, report);
    EXPECT_EQ(s.message().rfind("datagen: shard 0: ", 0), 0u) << s.message();
    EXPECT_NE(s.message().find("was made with params_per_scene = 3, not 2"), std::string::npos)
        << s.message();
  }
}

TEST(Datagen, AWriterKilledMidShardIsRedoneToTheSameBytes) {
  const std::string dir = scratch("killed");
  DatagenOptions o = small(dir);
  o.shards = {0};
  std::vector<ShardSpec> specs;
  ASSERT_TRUE(plan_shards(o, specs).is_ok());
  const std::string path = specs[0].path;
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    DatagenReport r;
    ::_exit(generate_dataset(o, r).is_ok() ? 0 : 1);
  }
  // Kill it as soon as it has started writing (two scenes take seconds).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::error_code ec;
  while (!(fs::exists(path + ".tmp", ec) && fs::file_size(path + ".tmp", ec) > 0) &&
         !fs::exists(path, ec) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the writer finished before it could be killed";
  EXPECT_FALSE(fs::exists(path));
  DatagenReport report;
  ASSERT_TRUE(generate_dataset(o, report).is_ok());
  ASSERT_EQ(report.shards.size(), 1u);
  EXPECT_EQ(report.shards[0].state, ShardResult::State::kWritten);
  EXPECT_EQ(bytes_of(path), bytes_of(reference_dir() + "/" + fs::path(path).filename().string()));
}

TEST(Datagen, ExecutedOnlyLeavesOutTheRejected) {
  const std::string dir = scratch("executed_only");
  DatagenOptions o = small(dir);
  o.executed_only = true;
  o.shards = {0};
  DatagenReport report;
  ASSERT_TRUE(generate_dataset(o, report).is_ok());
  std::vector<ShardSpec> specs;
  ASSERT_TRUE(plan_shards(o, specs).is_ok());
  std::vector<DatagenSample> all =
      samples_of(reference_dir() + "/" + fs::path(specs[0].path).filename().string(), false);
  std::vector<DatagenSample> kept;
  for (const DatagenSample& s : all)
    if (s.end != "rejected") kept.push_back(s);
  const std::vector<DatagenSample> got = samples_of(specs[0].path, false);
  ASSERT_EQ(got.size(), kept.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].scene_id, kept[i].scene_id);
    EXPECT_EQ(got[i].parameter_index, kept[i].parameter_index);
    EXPECT_EQ(got[i].end, kept[i].end);
  }
}

// Decoded like the Node reader decodes, for its sidecar.
std::string decoded(const std::string& topic, const logs::MessageView& m) {
  const auto parse = [&](google::protobuf::Message& msg) {
    EXPECT_TRUE(msg.ParseFromArray(m.data.data(), static_cast<int>(m.data.size())));
    return logs::canonical_json(msg);
  };
  if (topic == "/train/sample") {
    pivot::PreconditionSample s;
    return parse(s);
  }
  if (topic == "/run/info") {
    pivot::RunInfo s;
    return parse(s);
  }
  foxglove::Log s;
  return parse(s);
}

TEST(Datagen, MergedShardsAreOneDatasetTheIndependentReaderAgreesWith) {
  std::vector<ShardSpec> specs;
  ASSERT_TRUE(plan_shards(small(reference_dir()), specs).is_ok());
  std::vector<std::string> inputs;
  for (const ShardSpec& s : specs) inputs.push_back(s.path);
  const std::string merged = logs::testing::log_dir() + "/datagen_merged.mcap";
  logs::MergeReport report;
  ASSERT_TRUE(logs::merge_mcap(inputs, merged, report).is_ok());
  ASSERT_TRUE(logs::validate_mcap(merged).is_ok());
  EXPECT_EQ(report.inputs, 2u);
  EXPECT_EQ(report.metadata, 2u);  // one closing record per shard (its seeds make it unique)
  // The merged samples are the shards' samples, in order.
  std::vector<DatagenSample> want;
  for (const std::string& in : inputs) {
    const std::vector<DatagenSample> part = samples_of(in);
    want.insert(want.end(), part.begin(), part.end());
  }
  const std::vector<DatagenSample> got = samples_of(merged);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].scene_id, want[i].scene_id) << i;
    EXPECT_EQ(got[i].parameter_index, want[i].parameter_index) << i;
    EXPECT_EQ(got[i].param, want[i].param) << i;
    EXPECT_EQ(got[i].object_xyz, want[i].object_xyz) << i;
  }
  // What the Node reader must find: every message of the shards, sequences counted per topic.
  logs::testing::Sidecar truth;
  std::map<std::string, std::uint32_t> sequence;
  for (const std::string& in : inputs) {
    logs::McapReader reader;
    ASSERT_TRUE(reader.open(in).is_ok());
    ASSERT_TRUE(reader
                    .read_messages({},
                                   [&](const logs::MessageEvent& e) {
                                     const std::string& topic = e.channel.topic;
                                     truth.messages.push_back(
                                         {topic, 0, sequence[topic]++, e.message.log_time,
                                          e.message.publish_time,
                                          logs::Bytes(e.message.data.begin(), e.message.data.end()),
                                          decoded(topic, e.message)});
                                     return true;
                                   })
                    .is_ok());
    for (const logs::MetadataIndex& index : reader.metadata_indexes()) {
      logs::Metadata m;
      ASSERT_TRUE(reader.read_metadata(index, m).is_ok());
      truth.metadata.push_back(m);
    }
  }
  std::set<std::string> names;
  for (const auto& m : truth.messages)
    names.insert(m.topic == "/train/sample" ? "pivot.PreconditionSample"
                 : m.topic == "/run/info"   ? "pivot.RunInfo"
                                            : "foxglove.Log");
  truth.schema_names.assign(names.begin(), names.end());
  truth.write(merged);
  // And the trainer's contract holds on it: topic, schema, and fields the trainer reads.
  logs::FileSummary summary;
  ASSERT_TRUE(logs::summarize_mcap(merged, summary).is_ok());
  std::uint64_t samples = 0;
  for (const auto& c : summary.channels)
    if (c.channel.topic == "/train/sample") {
      EXPECT_EQ(c.schema_name, "pivot.PreconditionSample");
      samples = c.message_count;
    }
  EXPECT_EQ(samples, want.size());
}

}  // namespace
}  // namespace pivot::sim
