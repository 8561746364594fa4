// The recorder writes protobuf messages on the Foxglove well-known schemas (and pivot's own) so
// that a reader with nothing but the file can decode them: checked here through a descriptor pool
// built from the file, and by the independent Node reader through the sidecar this test writes.
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <random>

#include "foxglove/CameraCalibration.pb.h"
#include "foxglove/CompressedImage.pb.h"
#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/Log.pb.h"
#include "foxglove/PointCloud.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "foxglove/PosesInFrame.pb.h"
#include "foxglove/RawImage.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "mcap_test_util.hpp"
#include "pivot/RunInfo.pb.h"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/protobuf_json.hpp"
#include "pivot/logs/recorder.hpp"

namespace pivot::logs {
namespace {

namespace pb = google::protobuf;

struct Rng {
  std::mt19937 g{42};
  double real(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(g); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(g); }
};

void pose(foxglove::Pose* p, Rng& r) {
  p->mutable_position()->set_x(r.real(-1, 1)), p->mutable_position()->set_y(r.real(-1, 1)),
      p->mutable_position()->set_z(r.real(0, 1));
  p->mutable_orientation()->set_z(0.6), p->mutable_orientation()->set_w(0.8);
}
void color(foxglove::Color* c, Rng& r) {
  c->set_r(r.real(0, 1)), c->set_g(r.real(0, 1)), c->set_b(r.real(0, 1)), c->set_a(1);
}
void stamp(pb::Timestamp* t, std::uint64_t ns) {
  t->set_seconds(static_cast<std::int64_t>(ns / 1000000000)),
      t->set_nanos(static_cast<int>(ns % 1000000000));
}

// One message of every schema pivot logs, with random content.
std::vector<std::pair<std::string, std::unique_ptr<pb::Message>>> sample_messages(Rng& r,
                                                                                  std::uint64_t t) {
  std::vector<std::pair<std::string, std::unique_ptr<pb::Message>>> out;
  auto cloud = std::make_unique<foxglove::PointCloud>();
  stamp(cloud->mutable_timestamp(), t), cloud->set_frame_id("world"),
      pose(cloud->mutable_pose(), r), cloud->set_point_stride(16);
  for (auto [name, off] : {std::pair{"x", 0}, {"y", 4}, {"z", 8}, {"label", 12}}) {
    auto* f = cloud->add_fields();
    f->set_name(name), f->set_offset(off),
        f->set_type(off == 12 ? foxglove::PackedElementField::UINT32
                              : foxglove::PackedElementField::FLOAT32);
  }
  std::string data(16 * 50, '\0');
  for (auto& c : data) c = static_cast<char>(r.integer(0, 255));
  cloud->set_data(data);
  out.emplace_back("/cloud", std::move(cloud));

  auto raw = std::make_unique<foxglove::RawImage>();
  stamp(raw->mutable_timestamp(), t), raw->set_frame_id("cam_front"), raw->set_width(8),
      raw->set_height(4), raw->set_encoding("16UC1"), raw->set_step(16);
  raw->set_data(std::string(64, '\x07'));
  out.emplace_back("/camera/depth", std::move(raw));

  auto jpeg = std::make_unique<foxglove::CompressedImage>();
  stamp(jpeg->mutable_timestamp(), t), jpeg->set_frame_id("cam_front"), jpeg->set_format("png"),
      jpeg->set_data("\x89PNG\r\n");
  out.emplace_back("/camera/debug", std::move(jpeg));

  auto calib = std::make_unique<foxglove::CameraCalibration>();
  stamp(calib->mutable_timestamp(), t), calib->set_frame_id("cam_front"), calib->set_width(320),
      calib->set_height(240), calib->set_distortion_model("plumb_bob");
  for (int i = 0; i < 5; ++i) calib->add_d(0);
  for (double k : {300.0, 0.0, 160.0, 0.0, 300.0, 120.0, 0.0, 0.0, 1.0})
    calib->add_k(k + r.real(0, 1e-3));
  for (int i = 0; i < 9; ++i) calib->add_r(i % 4 == 0);
  for (int i = 0; i < 12; ++i) calib->add_p(i == 0 ? 300.0 : 0.0);
  out.emplace_back("/camera/calibration", std::move(calib));

  auto tfs = std::make_unique<foxglove::FrameTransforms>();
  auto* tf = tfs->add_transforms();
  stamp(tf->mutable_timestamp(), t), tf->set_parent_frame_id("world"),
      tf->set_child_frame_id("object");
  tf->mutable_translation()->set_x(r.real(-1, 1)), tf->mutable_rotation()->set_w(1);
  out.emplace_back("/tf", std::move(tfs));

  auto pif = std::make_unique<foxglove::PoseInFrame>();
  stamp(pif->mutable_timestamp(), t), pif->set_frame_id("world"), pose(pif->mutable_pose(), r);
  out.emplace_back("/object/pose", std::move(pif));
  auto poses = std::make_unique<foxglove::PosesInFrame>();
  stamp(poses->mutable_timestamp(), t), poses->set_frame_id("world"), pose(poses->add_poses(), r),
      pose(poses->add_poses(), r);
  out.emplace_back("/plan/poses", std::move(poses));

  auto scene = std::make_unique<foxglove::SceneUpdate>();
  auto* e = scene->add_entities();
  stamp(e->mutable_timestamp(), t), e->set_frame_id("world"), e->set_id("object"),
      e->set_frame_locked(true);
  auto* kv = e->add_metadata();
  kv->set_key("shape"), kv->set_value("cuboid");
  auto* cube = e->add_cubes();
  pose(cube->mutable_pose(), r), cube->mutable_size()->set_x(0.1), color(cube->mutable_color(), r);
  auto* cyl = e->add_cylinders();
  pose(cyl->mutable_pose(), r), cyl->mutable_size()->set_z(0.2), cyl->set_bottom_scale(1),
      cyl->set_top_scale(1), color(cyl->mutable_color(), r);
  auto* arrow = e->add_arrows();
  pose(arrow->mutable_pose(), r), arrow->set_shaft_length(0.1), arrow->set_head_length(0.02),
      color(arrow->mutable_color(), r);
  auto* line = e->add_lines();
  line->set_type(foxglove::LinePrimitive::LINE_LIST), line->set_thickness(0.01);
  for (int i = 0; i < 4; ++i)
    line->add_points()->set_x(r.real(-1, 1)), line->add_indices(static_cast<std::uint32_t>(i));
  auto* text = e->add_texts();
  pose(text->mutable_pose(), r), text->set_billboard(true), text->set_font_size(12),
      text->set_text("contact \"A\"\n");
  auto* sphere = e->add_spheres();
  pose(sphere->mutable_pose(), r), sphere->mutable_size()->set_x(0.01);
  auto* del = scene->add_deletions();
  stamp(del->mutable_timestamp(), t), del->set_type(foxglove::SceneEntityDeletion::MATCHING_ID),
      del->set_id("old");
  out.emplace_back("/scene", std::move(scene));

  auto log = std::make_unique<foxglove::Log>();
  stamp(log->mutable_timestamp(), t), log->set_level(foxglove::Log::WARNING),
      log->set_message("solver: 3 iterations"), log->set_name("hfvc");
  log->set_file("hfvc.cpp"), log->set_line(42);
  out.emplace_back("/log", std::move(log));

  auto info = std::make_unique<pivot::RunInfo>();
  info->set_command("pivot test"), info->set_seed(0xFFFFFFFFFFFFull), info->set_version("0.1.0");
  out.emplace_back("/run/info", std::move(info));
  return out;
}

TEST(Recorder, EveryLoggedSchemaDecodesFromTheFileAlone) {
  const std::string path = testing::log_dir() + "/recorder_schemas.mcap";
  Recorder rec;
  ASSERT_TRUE(rec.open(path).is_ok());
  Rng rng;
  testing::Sidecar truth;
  std::map<std::string, std::vector<std::string>> json_by_topic;
  std::map<std::string, std::uint32_t> seq;
  for (std::uint64_t step = 0; step < 20; ++step) {
    const std::uint64_t t = 1000 + step * 100000000ull;
    for (auto& [topic, msg] : sample_messages(rng, t)) {
      ASSERT_TRUE(rec.write(topic, *msg, t).is_ok());
      const std::string bytes = msg->SerializeAsString();
      truth.messages.push_back(
          {topic, 0, seq[topic]++, t, t, Bytes(bytes.begin(), bytes.end()), canonical_json(*msg)});
      std::string json;
      pb::util::JsonPrintOptions o;
      o.preserve_proto_field_names = true;
      ASSERT_TRUE(pb::util::MessageToJsonString(*msg, &json, o).ok());
      json_by_topic[topic].push_back(json);
    }
  }
  ASSERT_TRUE(rec.close().is_ok());
  for (auto& [topic, list] : json_by_topic) (void)topic;
  std::set<std::string> names;
  for (auto& [topic, msg] : sample_messages(rng, 0))
    names.insert(msg->GetDescriptor()->full_name());
  truth.schema_names.assign(names.begin(), names.end());
  truth.write(path);

  // Read back with a decoder that knows only the file: the same JSON as the original messages.
  const Status valid = validate_mcap(path);
  ASSERT_TRUE(valid.is_ok()) << valid.message();
  McapReader reader;
  ASSERT_TRUE(reader.open(path).is_ok());
  ProtobufDecoder decoder;
  std::map<std::string, std::size_t> seen;
  std::string json;
  ASSERT_TRUE(
      reader
          .read_messages({},
                         [&](const MessageEvent& e) {
                           EXPECT_TRUE(decoder.to_json(*e.schema, e.message.data, json).is_ok());
                           EXPECT_EQ(json, json_by_topic[e.channel.topic][seen[e.channel.topic]++]);
                           return true;
                         })
          .is_ok());
  EXPECT_EQ(seen.size(), json_by_topic.size());
  for (const auto& [id, schema] : reader.schemas()) EXPECT_EQ(schema.encoding, "protobuf");
}

TEST(Recorder, DescriptorSetListsDependenciesFirst) {
  const Bytes fds = file_descriptor_set(*foxglove::SceneUpdate::descriptor());
  pb::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromArray(fds.data(), static_cast<int>(fds.size())));
  std::set<std::string> loaded;
  for (const auto& file : set.file()) {
    for (const auto& dep : file.dependency())
      EXPECT_TRUE(loaded.count(dep)) << file.name() << " before " << dep;
    loaded.insert(file.name());
  }
  EXPECT_TRUE(loaded.count("foxglove/SceneUpdate.proto"));
  EXPECT_TRUE(loaded.count("google/protobuf/timestamp.proto"));
  EXPECT_EQ(set.file(set.file_size() - 1).name(), "foxglove/SceneUpdate.proto");
}

TEST(Recorder, RejectsASecondTypeOnATopic) {
  Bytes file;
  MemorySink sink(file);
  Recorder rec;
  ASSERT_TRUE(rec.open(sink).is_ok());
  foxglove::Log log;
  foxglove::PoseInFrame pose;
  ASSERT_TRUE(rec.write("/x", log, 0).is_ok());
  const Status s = rec.write("/x", pose, 1);
  EXPECT_NE(s.message().find("topic \"/x\" carries foxglove.Log, not foxglove.PoseInFrame"),
            std::string::npos)
      << s.message();
  ASSERT_TRUE(rec.close().is_ok());
}

TEST(Recorder, DecoderNamesWhatIsWrong) {
  ProtobufDecoder decoder;
  std::string json;
  Schema not_pb{1, "x.Y", "jsonschema", {}};
  EXPECT_NE(decoder.to_json(not_pb, {}, json).message().find("not protobuf"), std::string::npos);
  Schema garbage{2, "x.Y", "protobuf", {0xFF, 0xFF, 0xFF}};
  EXPECT_NE(decoder.to_json(garbage, {}, json).message().find("is not a FileDescriptorSet"),
            std::string::npos);
  const Bytes fds = file_descriptor_set(*foxglove::Log::descriptor());
  Schema wrong_name{3, "foxglove.Nope", "protobuf", fds};
  EXPECT_NE(decoder.to_json(wrong_name, {}, json).message().find("no message of that name"),
            std::string::npos);
  Schema log{4, "foxglove.Log", "protobuf", fds};
  const Bytes bad = {0x0A, 0xFF};  // field 1, length 255, no bytes
  EXPECT_NE(decoder.to_json(log, bad, json).message().find("do not parse as foxglove.Log"),
            std::string::npos);
}

// What libprotobuf would print on stderr (descriptor errors, invalid UTF-8) goes into the one-line
// error instead.
TEST(Recorder, DecoderCapturesLibprotobufsOwnMessages) {
  ProtobufDecoder decoder;
  std::string json;
  google::protobuf::FileDescriptorSet set;
  auto* file = set.add_file();
  file->set_name("broken.proto");
  file->set_package("x");
  auto* message = file->add_message_type();
  message->set_name("Y");
  auto* field = message->add_field();
  field->set_name("z");
  field->set_number(1);
  field->set_type_name(".x.Missing");  // names a type the set does not define
  const std::string bytes = set.SerializeAsString();
  const Schema broken{5, "x.Y", "protobuf", Bytes(bytes.begin(), bytes.end())};
  const std::string msg = decoder.to_json(broken, {}, json).message();
  EXPECT_NE(msg.find("schema x.Y: file broken.proto does not load: broken.proto x.Y.z: "
                     "\".x.Missing\" is not defined."),
            std::string::npos)
      << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  // A string field holding invalid UTF-8: libprotobuf's ERROR line is captured.
  const Bytes fds = file_descriptor_set(*foxglove::Log::descriptor());
  const Schema log{6, "foxglove.Log", "protobuf", fds};
  const Bytes invalid_utf8 = {0x22, 0x02, 0xC3, 0x28};  // field 4 (name), 2 bytes, not UTF-8
  const std::string err = decoder.to_json(log, invalid_utf8, json).message();
  EXPECT_NE(err.find("do not parse as foxglove.Log (libprotobuf: String field 'foxglove.Log."),
            std::string::npos)
      << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
}

}  // namespace
}  // namespace pivot::logs
