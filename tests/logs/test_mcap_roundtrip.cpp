// Round trips through McapWriter and both readers, over every record type, compression and chunk
// size, and an empty file. The truth is the list of what was written.
#include <gtest/gtest.h>

#include <map>
#include <tuple>

#include "mcap_test_util.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/mcap_writer.hpp"

namespace pivot::logs {
namespace {

using testing::Sidecar;
using testing::WrittenMessage;

struct Written {
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  Sidecar content;
};

// Two schemas, three channels (one schemaless), `n` messages of random sizes at shuffled times,
// two attachments and two metadata records.
Status write_scenario(McapWriter& w, std::size_t n, std::uint32_t seed, Written& out) {
  std::mt19937 rng(seed);
  const Bytes schema_a = testing::random_bytes(rng, 40), schema_b = testing::random_bytes(rng, 7);
  std::uint16_t sa = 0, sb = 0;
  PIVOT_RETURN_IF_ERROR(w.add_schema("test.A", "x-test", schema_a, sa));
  PIVOT_RETURN_IF_ERROR(w.add_schema("test.B", "jsonschema", schema_b, sb));
  out.schemas = {{sa, "test.A", "x-test", schema_a}, {sb, "test.B", "jsonschema", schema_b}};
  const std::vector<std::tuple<std::uint16_t, std::string, std::string>> defs = {
      {sa, "/a", "x-test"}, {sb, "/b", "json"}, {0, "/raw", "custom"}};
  for (const auto& [schema, topic, enc] : defs) {
    std::uint16_t id = 0;
    const KeyValueMap meta{{"topic_note", topic + " channel"}};
    PIVOT_RETURN_IF_ERROR(w.add_channel(schema, topic, enc, meta, id));
    out.channels.push_back({id, schema, topic, enc, meta});
  }
  std::uniform_int_distribution<int> size(0, 2000), channel(0, 2);
  std::uniform_int_distribution<std::uint64_t> jitter(0, 5000000);
  std::vector<std::uint32_t> seq(3, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = channel(rng);
    WrittenMessage m{out.channels[c].topic,
                     out.channels[c].id,
                     seq[c]++,
                     1000000000ull + i * 1000000ull + jitter(rng),
                     0,
                     testing::random_bytes(rng, static_cast<std::size_t>(size(rng))),
                     ""};
    m.publish_time = m.log_time + 17;
    PIVOT_RETURN_IF_ERROR(w.write({m.channel_id, m.sequence, m.log_time, m.publish_time, m.data}));
    out.content.messages.push_back(std::move(m));
    if (i == n / 2) {
      Attachment a{5, 6, "calibration.yaml", "text/yaml", testing::random_bytes(rng, 300), 0};
      PIVOT_RETURN_IF_ERROR(w.write_attachment(a));
      out.content.attachments.push_back(a);
      Metadata md{"robot", {{"name", "panda"}, {"dof", "7"}}};
      PIVOT_RETURN_IF_ERROR(w.write_metadata(md));
      out.content.metadata.push_back(md);
    }
  }
  Attachment last{9, 10, "empty.bin", "application/octet-stream", {}, 0};
  PIVOT_RETURN_IF_ERROR(w.write_attachment(last));
  out.content.attachments.push_back(last);
  Metadata md{"scene", {}};
  PIVOT_RETURN_IF_ERROR(w.write_metadata(md));
  out.content.metadata.push_back(md);
  out.content.schema_names = {"test.A", "test.B"};
  return Status::ok();
}

std::vector<WrittenMessage> in_log_time_order(std::vector<WrittenMessage> v) {
  std::stable_sort(v.begin(), v.end(),
                   [](const auto& a, const auto& b) { return a.log_time < b.log_time; });
  return v;
}

template <typename M>
void expect_same(const WrittenMessage& w, const M& m, const Channel& c) {
  EXPECT_EQ(w.topic, c.topic);
  EXPECT_EQ(w.sequence, m.sequence);
  EXPECT_EQ(w.log_time, m.log_time);
  EXPECT_EQ(w.publish_time, m.publish_time);
  EXPECT_EQ(w.data, Bytes(m.data.begin(), m.data.end()));
}

// Indexed reading: definitions, all messages in log-time order, filters, attachments, metadata.
void check_indexed(const ByteSource& src, const Written& w, bool expect_index) {
  McapReader r;
  ASSERT_TRUE(r.open(src).is_ok());
  EXPECT_EQ(r.has_summary(), expect_index);
  ASSERT_EQ(r.schemas().size(), w.schemas.size());
  for (const Schema& s : w.schemas) EXPECT_EQ(r.schemas().at(s.id), s);
  for (const Channel& c : w.channels) EXPECT_EQ(r.channels().at(c.id), c);

  const auto expected = in_log_time_order(w.content.messages);
  std::size_t i = 0;
  ASSERT_TRUE(r.read_messages({}, [&](const MessageEvent& e) {
                 if (i < expected.size()) expect_same(expected[i], e.message, e.channel);
                 ++i;
                 return true;
               }).is_ok());
  EXPECT_EQ(i, expected.size());

  // Topic and time filters against a filter applied to the truth.
  ReadMessagesOptions f;
  f.topics = {"/b", "/raw"};
  f.start_time = 1000000000ull + expected.size() * 250000ull;
  f.end_time = 1000000000ull + expected.size() * 750000ull;
  std::vector<WrittenMessage> want;
  for (const auto& m : expected) {
    if (m.topic != "/a" && m.log_time >= f.start_time && m.log_time < f.end_time) want.push_back(m);
  }
  i = 0;
  ASSERT_TRUE(r.read_messages(f, [&](const MessageEvent& e) {
                 if (i < want.size()) expect_same(want[i], e.message, e.channel);
                 ++i;
                 return true;
               }).is_ok());
  EXPECT_EQ(i, want.size());

  if (!expect_index) return;
  ASSERT_EQ(r.attachment_indexes().size(), w.content.attachments.size());
  for (std::size_t k = 0; k < w.content.attachments.size(); ++k) {
    Attachment a;
    ASSERT_TRUE(r.read_attachment(r.attachment_indexes()[k], a).is_ok());
    EXPECT_EQ(a.name, w.content.attachments[k].name);
    EXPECT_EQ(a.data, w.content.attachments[k].data);
    EXPECT_NE(a.crc, 0u);
  }
  ASSERT_EQ(r.metadata_indexes().size(), w.content.metadata.size());
  for (std::size_t k = 0; k < w.content.metadata.size(); ++k) {
    Metadata m;
    ASSERT_TRUE(r.read_metadata(r.metadata_indexes()[k], m).is_ok());
    EXPECT_EQ(m.name, w.content.metadata[k].name);
    EXPECT_EQ(m.metadata, w.content.metadata[k].metadata);
  }
  ASSERT_TRUE(r.statistics().has_value());
  EXPECT_EQ(r.statistics()->message_count, w.content.messages.size());
  EXPECT_EQ(r.statistics()->channel_count, 3u);
  EXPECT_EQ(r.statistics()->attachment_count, 2u);
}

// Streamed reading sees the messages in the order they were written.
void check_streamed(const ByteSource& src, const Written& w) {
  McapStreamReader s(src);
  Record rec;
  bool done = false;
  std::size_t i = 0, attachments = 0, metadata = 0;
  bool footer = false;
  std::map<std::uint16_t, Channel> channels;
  while (true) {
    const Status st = s.next(rec, done);
    ASSERT_TRUE(st.is_ok()) << st.message();
    if (done) break;
    if (auto* c = std::get_if<Channel>(&rec)) channels[c->id] = *c;
    if (auto* m = std::get_if<Message>(&rec)) {
      ASSERT_LT(i, w.content.messages.size());
      expect_same(w.content.messages[i++], *m, channels.at(m->channel_id));
    }
    attachments += std::holds_alternative<Attachment>(rec);
    metadata += std::holds_alternative<Metadata>(rec);
    footer |= std::holds_alternative<Footer>(rec);
  }
  EXPECT_EQ(i, w.content.messages.size());
  EXPECT_EQ(attachments, w.content.attachments.size());
  EXPECT_EQ(metadata, w.content.metadata.size());
  EXPECT_TRUE(footer);
}

struct Variant {
  Compression compression;
  std::uint64_t chunk_size;
  bool chunked;
};

class RoundTrip : public ::testing::TestWithParam<Variant> {};

TEST_P(RoundTrip, EveryRecordTypeSurvives) {
  const Variant v = GetParam();
  Bytes file;
  MemorySink sink(file);
  McapWriter w;
  WriterOptions o;
  o.compression = v.compression;
  o.chunk_size = v.chunk_size;
  o.chunked = v.chunked;
  ASSERT_TRUE(w.open(sink, o).is_ok());
  Written truth;
  ASSERT_TRUE(write_scenario(w, 400, 7, truth).is_ok());
  ASSERT_TRUE(w.close().is_ok());
  EXPECT_EQ(w.bytes_written(), file.size());
  MemorySource src(file);
  check_indexed(src, truth, v.chunked);
  check_streamed(src, truth);
}

std::string variant_name(const ::testing::TestParamInfo<Variant>& info) {
  const char* c[] = {"none", "lz4", "zstd"};
  return std::string(c[static_cast<int>(info.param.compression)]) + "_" +
         std::to_string(info.param.chunk_size) + (info.param.chunked ? "_chunked" : "_unchunked");
}

INSTANTIATE_TEST_SUITE_P(
    AllCompressionsAndChunkSizes, RoundTrip,
    ::testing::Values(Variant{Compression::kNone, 1, true}, Variant{Compression::kNone, 4096, true},
                      Variant{Compression::kNone, 1 << 20, true},
                      Variant{Compression::kLz4, 1, true}, Variant{Compression::kLz4, 4096, true},
                      Variant{Compression::kLz4, 1 << 20, true},
                      Variant{Compression::kZstd, 1, true}, Variant{Compression::kZstd, 4096, true},
                      Variant{Compression::kZstd, 1 << 20, true},
                      Variant{Compression::kNone, 4096, false},
                      Variant{Compression::kNone, 1 << 20, false}),
    variant_name);

TEST(RoundTrip, EmptyFileIsValidAndHasNoMessages) {
  for (bool chunked : {true, false}) {
    Bytes file;
    MemorySink sink(file);
    McapWriter w;
    WriterOptions o;
    o.chunked = chunked;
    ASSERT_TRUE(w.open(sink, o).is_ok());
    ASSERT_TRUE(w.close().is_ok());
    MemorySource src(file);
    McapReader r;
    ASSERT_TRUE(r.open(src).is_ok());
    EXPECT_TRUE(r.schemas().empty());
    std::size_t n = 0;
    ASSERT_TRUE(r.read_messages({}, [&](const MessageEvent&) { return ++n, true; }).is_ok());
    EXPECT_EQ(n, 0u);
    ASSERT_TRUE(r.statistics().has_value());
    EXPECT_EQ(r.statistics()->message_count, 0u);
  }
}

TEST(RoundTrip, MinimalFileWithoutSummaryStillReads) {
  Bytes file;
  MemorySink sink(file);
  McapWriter w;
  WriterOptions o;
  o.statistics = o.chunk_indexes = o.attachment_indexes = o.metadata_indexes = false;
  o.repeat_channels = o.repeat_schemas = o.summary_offsets = o.message_indexes = o.crcs = false;
  ASSERT_TRUE(w.open(sink, o).is_ok());
  Written truth;
  ASSERT_TRUE(write_scenario(w, 50, 3, truth).is_ok());
  ASSERT_TRUE(w.close().is_ok());
  MemorySource src(file);
  check_indexed(src, truth, false);
  check_streamed(src, truth);
}

TEST(RoundTrip, StoppingEarlyAndWritingToAClosedWriter) {
  Bytes file;
  MemorySink sink(file);
  McapWriter w;
  ASSERT_TRUE(w.open(sink).is_ok());
  Written truth;
  ASSERT_TRUE(write_scenario(w, 100, 5, truth).is_ok());
  ASSERT_TRUE(w.close().is_ok());
  const Status late = w.write({1, 0, 0, 0, {}});
  EXPECT_FALSE(late.is_ok());
  EXPECT_NE(late.message().find("not open"), std::string::npos);
  MemorySource src(file);
  McapReader r;
  ASSERT_TRUE(r.open(src).is_ok());
  int n = 0;
  ASSERT_TRUE(r.read_messages({}, [&](const MessageEvent&) { return ++n < 10; }).is_ok());
  EXPECT_EQ(n, 10);
}

TEST(RoundTrip, WriterRejectsBadDefinitions) {
  Bytes file;
  MemorySink sink(file);
  McapWriter w;
  ASSERT_TRUE(w.open(sink).is_ok());
  std::uint16_t id = 0;
  EXPECT_NE(w.add_channel(3, "/x", "json", {}, id).message().find("unknown schema id 3"),
            std::string::npos);
  ASSERT_TRUE(w.add_channel(0, "/x", "json", {}, id).is_ok());
  EXPECT_NE(w.add_channel(0, "/x", "json", {}, id).message().find("already has a channel"),
            std::string::npos);
  EXPECT_NE(w.write({9, 0, 0, 0, {}}).message().find("unknown channel id 9"), std::string::npos);
  ASSERT_TRUE(w.close().is_ok());
}

// Files for the independent reader: one per compression, with a sidecar of the truth.
TEST(RoundTrip, WritesLogsForTheIndependentReader) {
  for (Compression c : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    const std::string path = testing::log_dir() + "/roundtrip_" +
                             std::string(c == Compression::kNone ? "none" : compression_name(c)) +
                             ".mcap";
    McapWriter w;
    WriterOptions o;
    o.compression = c;
    o.chunk_size = 8192;
    ASSERT_TRUE(w.open(path, o).is_ok());
    Written truth;
    ASSERT_TRUE(write_scenario(w, 300, 11, truth).is_ok());
    ASSERT_TRUE(w.close().is_ok());
    const Status valid = validate_mcap(path);
    EXPECT_TRUE(valid.is_ok()) << valid.message();
    truth.content.write(path);
  }
}

}  // namespace
}  // namespace pivot::logs
