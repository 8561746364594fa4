// merge_mcap: schemas, channels and metadata deduplicated by content, messages input by input in
// log-time order with per-channel sequences renumbered, attachments kept, the result valid and
// indexed (and read back by the independent Node reader through its sidecar); bad inputs named.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "mcap_test_util.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/mcap_writer.hpp"

namespace pivot::logs {
namespace {

struct Written {
  std::string topic;
  std::uint64_t log_time;
  Bytes data;
};

Bytes text(const std::string& s) { return Bytes(s.begin(), s.end()); }

// A log with schemas A and B (registered in the order given), channels on them and a schemaless
// one, messages written out of log-time order, an attachment and metadata.
std::string write_input(const std::string& name, bool b_first, std::uint64_t t0,
                        std::vector<Written>& messages, const KeyValueMap& extra_metadata) {
  const std::string path = testing::scratch_dir() + "/" + name;
  McapWriter w;
  WriterOptions o;
  o.chunk_size = 256;  // several chunks
  EXPECT_TRUE(w.open(path, o).is_ok());
  std::uint16_t a = 0, b = 0, ca = 0, cb = 0, cj = 0;
  const Bytes schema_a = text("{\"title\":\"A\"}"), schema_b = text("{\"title\":\"B\"}");
  if (b_first) {
    EXPECT_TRUE(w.add_schema("pkg.B", "jsonschema", schema_b, b).is_ok());
  }
  EXPECT_TRUE(w.add_schema("pkg.A", "jsonschema", schema_a, a).is_ok());
  if (!b_first) {
    EXPECT_TRUE(w.add_schema("pkg.B", "jsonschema", schema_b, b).is_ok());
  }
  EXPECT_TRUE(w.add_channel(b, "/b", "json", {{"k", "v"}}, cb).is_ok());
  EXPECT_TRUE(w.add_channel(a, "/a", "json", {}, ca).is_ok());
  EXPECT_TRUE(w.add_channel(0, "/raw", "json", {}, cj).is_ok());
  const std::uint64_t order[] = {5, 1, 3, 9, 2, 7, 4, 8, 6, 0};
  std::vector<Written> mine;
  for (std::uint32_t i = 0; i < 10; ++i) {
    const std::uint16_t ch = i % 3 == 0 ? ca : i % 3 == 1 ? cb : cj;
    const std::string topic = ch == ca ? "/a" : ch == cb ? "/b" : "/raw";
    const Bytes data = text("{\"i\":" + std::to_string(i) + ",\"from\":\"" + name + "\"}");
    const std::uint64_t t = t0 + order[i] * 10;
    EXPECT_TRUE(w.write({ch, 100 + i, t, t, data}).is_ok());
    mine.push_back({topic, t, data});
  }
  // The merge delivers each input in log-time order.
  std::stable_sort(mine.begin(), mine.end(),
                   [](const Written& x, const Written& y) { return x.log_time < y.log_time; });
  messages.insert(messages.end(), mine.begin(), mine.end());
  Attachment att;
  att.name = name + ".txt";
  att.media_type = "text/plain";
  att.log_time = t0;
  att.data = text("attached to " + name);
  EXPECT_TRUE(w.write_attachment(att).is_ok());
  EXPECT_TRUE(w.write_metadata({"common", {{"project", "pivot"}}}).is_ok());
  EXPECT_TRUE(w.write_metadata({"own", extra_metadata}).is_ok());
  EXPECT_TRUE(w.close().is_ok());
  return path;
}

TEST(McapMerge, DeduplicatesByContentAndKeepsInputThenLogTimeOrder) {
  std::vector<Written> want;
  const std::string x = write_input("merge_x.mcap", false, 1000, want, {{"shard", "x"}});
  const std::string y = write_input("merge_y.mcap", true, 5000, want, {{"shard", "y"}});
  const std::string out = testing::log_dir() + "/merge_xy.mcap";
  MergeReport report;
  const Status s = merge_mcap({x, y}, out, report);
  ASSERT_TRUE(s.is_ok()) << s.message();
  EXPECT_EQ(report.inputs, 2u);
  EXPECT_EQ(report.messages, 20u);
  EXPECT_EQ(report.schemas, 2u);   // A and B once, though registered in other orders
  EXPECT_EQ(report.channels, 3u);  // /a, /b, /raw once each
  EXPECT_EQ(report.attachments, 2u);
  EXPECT_EQ(report.metadata, 3u);  // "common" twice but identical: once
  EXPECT_FALSE(std::filesystem::exists(out + ".tmp"));
  const Status valid = validate_mcap(out);
  ASSERT_TRUE(valid.is_ok()) << valid.message();

  // Streamed, the file holds the messages in input order, each input by log time, sequences
  // counting per channel.
  FileSource src;
  ASSERT_TRUE(src.open(out).is_ok());
  McapStreamReader stream(src);
  std::map<std::uint16_t, std::string> topics;
  std::vector<Message> got;
  Record r;
  bool done = false;
  while (stream.next(r, done).is_ok() && !done) {
    if (const auto* c = std::get_if<Channel>(&r)) topics[c->id] = c->topic;
    if (const auto* m = std::get_if<Message>(&r)) got.push_back(*m);
  }
  ASSERT_TRUE(done);
  ASSERT_EQ(got.size(), want.size());
  std::map<std::string, std::uint32_t> next_sequence;
  testing::Sidecar truth;
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(topics[got[i].channel_id], want[i].topic) << i;
    EXPECT_EQ(got[i].log_time, want[i].log_time) << i;
    EXPECT_EQ(got[i].data, want[i].data) << i;
    const std::uint32_t seq = next_sequence[want[i].topic]++;
    EXPECT_EQ(got[i].sequence, seq) << i;
    truth.messages.push_back(
        {want[i].topic, 0, seq, want[i].log_time, want[i].log_time, want[i].data, ""});
  }
  // The indexed reader: channel metadata kept, attachments and metadata readable.
  McapReader reader;
  ASSERT_TRUE(reader.open(out).is_ok());
  for (const auto& [id, c] : reader.channels()) {
    if (c.topic == "/b") {
      EXPECT_EQ(c.metadata, (KeyValueMap{{"k", "v"}}));
    }
  }
  ASSERT_EQ(reader.attachment_indexes().size(), 2u);
  for (const AttachmentIndex& index : reader.attachment_indexes()) {
    Attachment a;
    ASSERT_TRUE(reader.read_attachment(index, a).is_ok());
    truth.attachments.push_back(a);
  }
  for (const MetadataIndex& index : reader.metadata_indexes()) {
    Metadata m;
    ASSERT_TRUE(reader.read_metadata(index, m).is_ok());
    truth.metadata.push_back(m);
  }
  ASSERT_EQ(truth.metadata.size(), 3u);
  EXPECT_EQ(truth.metadata[0].name, "common");
  EXPECT_EQ(truth.metadata[2].metadata, (KeyValueMap{{"shard", "y"}}));
  EXPECT_EQ(truth.attachments[1].data, text("attached to merge_y.mcap"));
  truth.schema_names = {"pkg.A", "pkg.B"};
  truth.write(out);

  // Merging the merge with nothing else gives the same messages again.
  const std::string again = testing::scratch_dir() + "/merge_again.mcap";
  ASSERT_TRUE(merge_mcap({out}, again, report).is_ok());
  EXPECT_EQ(report.messages, 20u);
  EXPECT_EQ(report.metadata, 3u);
}

TEST(McapMerge, BadInputsAreNamed) {
  std::vector<Written> ignored;
  const std::string x = write_input("merge_bad_x.mcap", false, 0, ignored, {});
  MergeReport report;
  EXPECT_EQ(merge_mcap({}, "out.mcap", report).message(), "merge: no input logs");
  EXPECT_EQ(merge_mcap({x}, x, report).message(), "merge: the output " + x + " is also an input");

  // One topic on two different channels cannot be one channel of the output.
  const std::string other = testing::scratch_dir() + "/merge_other.mcap";
  {
    McapWriter w;
    ASSERT_TRUE(w.open(other).is_ok());
    std::uint16_t s = 0, c = 0;
    ASSERT_TRUE(w.add_schema("pkg.Other", "jsonschema", text("{}"), s).is_ok());
    ASSERT_TRUE(w.add_channel(s, "/a", "json", {}, c).is_ok());
    ASSERT_TRUE(w.close().is_ok());
  }
  const std::string out = testing::scratch_dir() + "/merge_bad_out.mcap";
  EXPECT_EQ(merge_mcap({x, other}, out, report).message(),
            "merge: " + other + ": channel /a differs from the one in " + x +
                " (schema, encoding or metadata)");
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_FALSE(std::filesystem::exists(out + ".tmp"));

  // A truncated input (a killed writer's) must be recovered first; the reader says what is wrong.
  const std::string cut = testing::scratch_dir() + "/merge_cut.mcap";
  std::filesystem::copy_file(x, cut, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(cut, std::filesystem::file_size(cut) - 20);
  const Status s = merge_mcap({x, cut}, out, report);
  EXPECT_EQ(s.message().rfind("merge: " + cut + ": ", 0), 0u) << s.message();
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(McapMerge, PathsAreFilesOrFoldersOfMcapFiles) {
  const std::string dir = testing::scratch_dir() + "/merge_paths";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/empty");
  for (const char* name : {"b.mcap", "a.mcap", "c.txt"}) std::ofstream(dir + "/" + name) << "x";
  std::vector<std::string> files;
  ASSERT_TRUE(expand_mcap_paths({dir, dir + "/c.txt"}, files).is_ok());
  EXPECT_EQ(files, (std::vector<std::string>{dir + "/a.mcap", dir + "/b.mcap", dir + "/c.txt"}));
  EXPECT_EQ(expand_mcap_paths({dir + "/empty"}, files).message(),
            dir + "/empty: no .mcap files in this folder");
  EXPECT_EQ(expand_mcap_paths({dir + "/none.mcap"}, files).message(),
            dir + "/none.mcap: no such file or folder");
}

}  // namespace
}  // namespace pivot::logs
