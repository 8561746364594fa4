// The .pvw weight file: byte layout, round trip, and every malformed-file error with its message.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "pivot/inference/engine.hpp"
#include "pivot/inference/weights.hpp"
#include "pivot/logs/crc32.hpp"

namespace pivot::inference {
namespace {

std::uint32_t read_u32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return b[at] | b[at + 1] << 8 | b[at + 2] << 16 | static_cast<std::uint32_t>(b[at + 3]) << 24;
}
void write_u32(std::vector<std::uint8_t>* b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) (*b)[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
// Recomputes the trailing checksum after an edit.
void reseal(std::vector<std::uint8_t>* b) {
  write_u32(b, b->size() - 4, logs::crc32(b->data(), b->size() - 4));
}
std::string parse_error(const std::vector<std::uint8_t>& b) {
  WeightFile w;
  const logs::Status st = parse_weights(b.data(), b.size(), &w);
  return st.is_ok() ? "ok" : st.message();
}
std::string scratch(const std::string& name) {
  return std::string(PIVOT_TEST_SCRATCH_DIR) + "/" + name;
}

TEST(Weights, ExpectedTensorsOfTheDefaultConfig) {
  const std::vector<Tensor> t = expected_tensors(ModelConfig{});
  ASSERT_EQ(t.size(), 24u);
  EXPECT_EQ(t[0].name, "sa1.0.weight");
  EXPECT_EQ(t[0].shape, (std::vector<std::uint64_t>{64, 16}));
  EXPECT_EQ(t[6].name, "sa2.0.weight");
  EXPECT_EQ(t[6].shape, (std::vector<std::uint64_t>{128, 131}));
  EXPECT_EQ(t[12].shape, (std::vector<std::uint64_t>{256, 259}));
  EXPECT_EQ(t[22].name, "head.2.weight");
  EXPECT_EQ(t[22].shape, (std::vector<std::uint64_t>{1, 256}));
  ModelConfig dyn;
  dyn.dynamics_head = true;
  EXPECT_EQ(expected_tensors(dyn).back().name, "dyn.0.bias");
  EXPECT_EQ(expected_tensors(dyn).back().shape, (std::vector<std::uint64_t>{3}));
}

TEST(Weights, ByteLayoutFollowsTheContract) {
  const WeightFile w = random_weights(ModelConfig{}, 3);
  const std::vector<std::uint8_t> b = serialize_weights(w);
  EXPECT_EQ(std::memcmp(b.data(), "PIVOTNN\0", 8), 0);
  EXPECT_EQ(read_u32(b, 8), 1u);
  const std::uint32_t config_len = read_u32(b, 12);
  const std::string json(reinterpret_cast<const char*>(b.data() + 16), config_len);
  EXPECT_NE(json.find("\"radius\":0.08"), std::string::npos) << json;
  EXPECT_EQ(read_u32(b, 16 + config_len), 24u);
  // First tensor: name length 12 "sa1.0.weight", rank 2, dims 64 16 (u64), dtype 0, 1024 floats.
  std::size_t at = 20 + config_len;
  EXPECT_EQ(read_u32(b, at), 12u);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b.data() + at + 4), 12), "sa1.0.weight");
  EXPECT_EQ(read_u32(b, at + 16), 2u);
  EXPECT_EQ(read_u32(b, at + 20), 64u);
  EXPECT_EQ(read_u32(b, at + 24), 0u);
  EXPECT_EQ(read_u32(b, at + 28), 16u);
  EXPECT_EQ(read_u32(b, at + 36), 0u);
  float first;
  std::memcpy(&first, b.data() + at + 40, 4);
  EXPECT_EQ(first, w.tensors[0].data[0]);
  EXPECT_EQ(read_u32(b, b.size() - 4), logs::crc32(b.data(), b.size() - 4));
}

TEST(Weights, RoundTripThroughAFile) {
  ModelConfig c;
  c.version = "run-42";
  c.dynamics_head = true;
  c.sa2.radius = 0.2f;
  const WeightFile w = random_weights(c, 11);
  const std::string path = scratch("roundtrip.pvw");
  ASSERT_TRUE(save_weights(w, path).is_ok());
  WeightFile r;
  const logs::Status st = load_weights(path, &r);
  ASSERT_TRUE(st.is_ok()) << st.message();
  EXPECT_EQ(r.config.version, "run-42");
  EXPECT_TRUE(r.config.dynamics_head);
  EXPECT_EQ(r.config.sa1.radius, 0.08f);
  EXPECT_EQ(r.config.sa2.radius, 0.2f);
  EXPECT_EQ(r.config.sa3_mlp, c.sa3_mlp);
  ASSERT_EQ(r.tensors.size(), w.tensors.size());
  for (std::size_t i = 0; i < w.tensors.size(); ++i) {
    EXPECT_EQ(r.tensors[i].name, w.tensors[i].name);
    EXPECT_EQ(r.tensors[i].shape, w.tensors[i].shape);
    EXPECT_EQ(r.tensors[i].data, w.tensors[i].data);
  }
  std::shared_ptr<const Model> m;
  EXPECT_TRUE(Model::load(path, &m).is_ok());
}

TEST(Weights, TruncatedFiles) {
  const std::vector<std::uint8_t> b = serialize_weights(random_weights(ModelConfig{}, 1));
  for (std::size_t cut : {std::size_t{0}, std::size_t{5}, std::size_t{11}, std::size_t{30},
                          std::size_t{1000}, b.size() / 2, b.size() - 5}) {
    const std::vector<std::uint8_t> t(b.begin(), b.begin() + cut);
    const std::string msg = parse_error(t);
    EXPECT_NE(msg.find("truncated weight file at offset"), std::string::npos) << cut << ": " << msg;
  }
  // Cut right before the checksum: the last 4 data bytes are taken as the checksum, and the
  // structure then runs out of bytes.
  const std::vector<std::uint8_t> t(b.begin(), b.end() - 4);
  EXPECT_NE(parse_error(t).find("truncated weight file at offset"), std::string::npos);
}

TEST(Weights, WrongMagicVersionChecksum) {
  std::vector<std::uint8_t> b = serialize_weights(random_weights(ModelConfig{}, 1));
  std::vector<std::uint8_t> magic = b;
  magic[0] = 'X';
  EXPECT_EQ(parse_error(magic).rfind("wrong magic", 0), 0u) << parse_error(magic);
  std::vector<std::uint8_t> version = b;
  write_u32(&version, 8, 2);
  EXPECT_EQ(parse_error(version), "unsupported weight file version 2 (this build reads 1)");
  std::vector<std::uint8_t> flipped = b;
  flipped[b.size() / 2] ^= 0x40;
  EXPECT_EQ(parse_error(flipped).rfind("checksum mismatch: file says 0x", 0), 0u)
      << parse_error(flipped);
}

TEST(Weights, MismatchedMissingAndExtraTensors) {
  WeightFile w = random_weights(ModelConfig{}, 5);
  // A weight of the wrong shape, sealed with a valid checksum so the shape check is reached.
  WeightFile wrong = w;
  for (Tensor& t : wrong.tensors) {
    if (t.name == "sa1.1.weight") {
      t.shape = {64, 65};
      t.data.resize(64 * 65);
    }
  }
  EXPECT_EQ(parse_error(serialize_weights(wrong)),
            "tensor sa1.1.weight has shape [64, 65] but config wants [64, 64]");
  WeightFile missing = w;
  missing.tensors.pop_back();
  EXPECT_EQ(parse_error(serialize_weights(missing)), "missing tensor head.2.bias");
  WeightFile extra = w;
  extra.tensors.push_back({"bn.running_mean", {4}, {0, 0, 0, 0}});
  EXPECT_EQ(parse_error(serialize_weights(extra)), "unexpected tensor bn.running_mean");
  // The config disagrees with the tensors: a wider sa1.2 in the config only.
  WeightFile cfg = w;
  cfg.config.sa1.mlp = {64, 64, 96};
  EXPECT_EQ(parse_error(serialize_weights(cfg)),
            "tensor sa1.2.weight has shape [128, 64] but config wants [96, 64]");
  // Writing refuses too, and Model::create says the same.
  const logs::Status st = save_weights(wrong, scratch("wrong.pvw"));
  EXPECT_NE(st.message().find("tensor sa1.1.weight has shape [64, 65]"), std::string::npos);
  std::shared_ptr<const Model> m;
  EXPECT_EQ(Model::create(missing, &m).message(), "missing tensor head.2.bias");
  WeightFile nan = w;
  nan.tensors[3].data[7] = NAN;
  EXPECT_EQ(Model::create(nan, &m).message(), "tensor sa1.1.bias value 7 is not finite");
}

TEST(Weights, CorruptedButResealedFilesNeverCrash) {
  // Random byte edits in the header, config and tensor headers, with the checksum recomputed so the
  // parser's structural checks are what stands between the bytes and the allocations.
  const std::vector<std::uint8_t> b = serialize_weights(random_weights(ModelConfig{}, 2));
  // Bytes up to the first tensor's data: magic, version, config, first tensor header.
  const std::size_t header = 20 + read_u32(b, 12) + 40;
  std::mt19937 rng(5);
  int rejected = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::uint8_t> c = b;
    const int edits = 1 + trial % 3;
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % header;
      c[at] = static_cast<std::uint8_t>(rng());
    }
    reseal(&c);
    WeightFile w;
    const logs::Status st = parse_weights(c.data(), c.size(), &w);
    if (!st.is_ok()) {
      ++rejected;
      EXPECT_FALSE(st.message().empty());
    }
  }
  // Nearly every edit of the structure or the config is caught (edits inside the free-text
  // "version" value, or a digit change that keeps a valid matching shape, are not errors).
  EXPECT_GT(rejected, 240) << rejected << " of 300";
}

// contact_relative travels in the config; files written before the key existed read as false; it
// needs the contact point's columns.
TEST(Weights, ContactRelativeFlag) {
  ModelConfig c;
  c.contact_relative = true;
  WeightFile r;
  const std::vector<std::uint8_t> with = serialize_weights(random_weights(c, 3));
  ASSERT_TRUE(parse_weights(with.data(), with.size(), &r).is_ok());
  EXPECT_TRUE(r.config.contact_relative);

  c.contact_relative = false;
  const std::vector<std::uint8_t> b = serialize_weights(random_weights(c, 3));
  const std::uint32_t config_len = read_u32(b, 12);
  std::string json(reinterpret_cast<const char*>(b.data() + 16), config_len);
  const std::string key = "\"contact_relative\":false,";  // keys are sorted: it comes first
  const std::size_t at = json.find(key);
  ASSERT_NE(at, std::string::npos) << json;
  json.erase(at, key.size());
  std::vector<std::uint8_t> old(b.begin(), b.begin() + 16);
  write_u32(&old, 12, static_cast<std::uint32_t>(json.size()));
  old.insert(old.end(), json.begin(), json.end());
  old.insert(old.end(), b.begin() + 16 + config_len, b.end());
  reseal(&old);
  r = WeightFile{};
  r.config.contact_relative = true;
  const logs::Status st = parse_weights(old.data(), old.size(), &r);
  ASSERT_TRUE(st.is_ok()) << st.message();
  EXPECT_FALSE(r.config.contact_relative);

  c.contact_relative = true;
  c.param_dim = 8;
  EXPECT_EQ(validate_weights(random_weights(c, 3)).message(),
            "config contact_relative needs the contact point q[9..11], but param_dim = 8");
}

TEST(Weights, BadConfigAndDtype) {
  std::vector<std::uint8_t> b = serialize_weights(random_weights(ModelConfig{}, 1));
  // Replace the config's "model" value by a same-length wrong name.
  const std::uint32_t config_len = read_u32(b, 12);
  std::string json(reinterpret_cast<const char*>(b.data() + 16), config_len);
  const std::size_t at = json.find("pointnet2");
  ASSERT_NE(at, std::string::npos);
  std::vector<std::uint8_t> name = b;
  name[16 + at] = 'Q';
  reseal(&name);
  EXPECT_EQ(parse_error(name).rfind("config model is \"Qointnet2_ssg_precondition\"", 0), 0u)
      << parse_error(name);
  std::vector<std::uint8_t> dtype = b;
  const std::size_t first = 20 + config_len;  // sa1.0.weight: dtype after name and two dims
  write_u32(&dtype, first + 4 + 12 + 4 + 16, 1);
  reseal(&dtype);
  EXPECT_EQ(parse_error(dtype), "unsupported dtype 1 for tensor sa1.0.weight (only 0 = f32)");
  EXPECT_EQ(load_weights(scratch("does-not-exist.pvw"), nullptr).message(),
            "cannot open weight file " + scratch("does-not-exist.pvw"));
}

// A config may not ask for more than the engine can hold or compute in reasonable time, and a
// file may not hold a tensor twice.
TEST(Weights, ConfigLimitsAndDuplicateTensors) {
  auto config_error = [](const ModelConfig& c) {
    WeightFile w;
    w.config = c;
    const logs::Status st = validate_weights(w);
    return st.is_ok() ? std::string("ok") : st.message();
  };
  ModelConfig c;
  c.head = {4097};
  EXPECT_EQ(config_error(c), "config head[0] = 4097 is not a width in 1..4096");
  c = ModelConfig{};
  c.n_object_points = 30000;
  c.n_env_points = 4096;
  EXPECT_EQ(config_error(c),
            "config point counts (30000 object, 4096 env) out of range (at least 1 object point, "
            "at most 16384 in all)");
  c = ModelConfig{};
  c.n_object_points = 8192;
  c.sa1 = {4096, 0.08f, 64, {64, 64, 128}};
  EXPECT_EQ(config_error(c),
            "config sa1: 4096 centroids x 64 neighbours x 128 channels = 33554432 activations per "
            "sample, more than the engine's 16777216");
  c.sa1 = {8192, 0.08f, 8, {16}};
  EXPECT_EQ(config_error(c),
            "config sa1: 8192 centroids over 8448 points = 69206016 ball-query distances per "
            "sample, more than 67108864");
  c = ModelConfig{};
  c.sa1.radius = 1e30f;
  EXPECT_EQ(config_error(c).rfind("config sa1.radius = ", 0), 0u);
  WeightFile w = random_weights(ModelConfig{}, 1);
  w.tensors.push_back(w.tensors.front());
  EXPECT_EQ(validate_weights(w).message(), "duplicate tensor " + w.tensors.front().name);
  EXPECT_EQ(load_weights("/dev/zero", &w).message(), "weight file /dev/zero is not a regular file");
}

// ../shared/regressions/weights: two self-consistent but huge configs (3.5 GB, minutes) are
// refused at load; finite but huge weights load, and the engine refuses their non-finite output.
TEST(Weights, RegressionInputs) {
  const std::string dir = std::string(PIVOT_SHARED_DIR) + "/regressions/weights/";
  if (!std::ifstream(dir + "blowup-case_48.pvw"))
    GTEST_SKIP() << "regression inputs not found at " << dir << " (a user's clone)";
  WeightFile w;
  EXPECT_EQ(load_weights(dir + "blowup-case_48.pvw", &w).message(),
            dir + "blowup-case_48.pvw: config point counts (30000 object, 4096 env) out of range " +
                "(at least 1 object point, at most 16384 in all)");
  EXPECT_EQ(load_weights(dir + "hang-case_584.pvw", &w).message(),
            dir + "hang-case_584.pvw: config point counts (65536 object, 4096 env) out of range " +
                "(at least 1 object point, at most 16384 in all)");
  ASSERT_TRUE(load_weights(dir + "ok_nonfinite_output-case_153.pvw", &w).is_ok());
  std::shared_ptr<const Model> model;
  ASSERT_TRUE(Model::create(w, &model).is_ok());
  std::unique_ptr<Engine> engine;
  ASSERT_TRUE(Engine::create(model, {Isa::kReference, 1, 16}, &engine).is_ok());
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  std::vector<float> obj(3 * 64), env(3 * 64), params(12 * 4);
  for (float& v : obj) v = u(rng);
  for (float& v : env) v = u(rng);
  for (float& v : params) v = u(rng);
  ASSERT_TRUE(engine->set_scene(obj.data(), 64, env.data(), 64).is_ok());
  std::vector<float> p(4);
  EXPECT_EQ(engine->score(params.data(), 4, p.data()).message(),
            "the model's output for parameter 0 is not finite (the weights overflow float32)");
}

}  // namespace
}  // namespace pivot::inference
