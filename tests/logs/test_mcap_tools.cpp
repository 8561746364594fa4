// validate_mcap catches every kind of summary/data disagreement; recover_mcap brings back exactly
// the messages of the chunks completed before a cut, at every cut point.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>

#include "mcap_test_util.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/mcap_writer.hpp"

namespace pivot::logs {
namespace {

struct Fixture {
  std::string path;
  std::vector<Bytes> payloads;                      // message i's data; sequence == i
  std::vector<std::uint64_t> messages_after_chunk;  // cumulative, per chunk
};

Fixture write_file(const std::string& name, Compression c, bool crcs = true, std::size_t n = 200) {
  Fixture fx{testing::scratch_dir() + "/" + name, {}, {}};
  McapWriter w;
  WriterOptions o;
  o.compression = c;
  o.chunk_size = 2048;
  o.crcs = crcs;
  o.on_chunk_written = [&](std::uint64_t, std::uint64_t messages) {
    fx.messages_after_chunk.push_back(messages);
  };
  EXPECT_TRUE(w.open(fx.path, o).is_ok());
  std::uint16_t s = 0, a = 0, b = 0;
  EXPECT_TRUE(w.add_schema("S", "x", Bytes{1}, s).is_ok());
  EXPECT_TRUE(w.add_channel(s, "/a", "x", {}, a).is_ok());
  EXPECT_TRUE(w.add_channel(s, "/b", "x", {}, b).is_ok());
  std::mt19937 rng(5);
  for (std::uint32_t i = 0; i < n; ++i) {
    fx.payloads.push_back(testing::random_bytes(rng, 20 + i % 90));
    EXPECT_TRUE(w.write({i % 3 ? a : b, i, 1000 + i, 1000 + i, fx.payloads.back()}).is_ok());
  }
  EXPECT_TRUE(w.write_metadata({"m", {{"k", "v"}}}).is_ok());
  EXPECT_TRUE(w.close().is_ok());
  return fx;
}

Bytes read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}
void write_bytes(const std::string& path, const Bytes& b) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

std::size_t find_record(const Bytes& f, Opcode op, std::size_t from = 8) {
  for (std::size_t pos = from; pos + 9 <= f.size();) {
    if (f[pos] == static_cast<std::uint8_t>(op)) return pos;
    std::uint64_t len = 0;
    std::memcpy(&len, f.data() + pos + 1, 8);
    pos += 9 + len;
  }
  return std::string::npos;
}

void expect_invalid(const Bytes& f, const std::string& phrase) {
  const std::string p = testing::scratch_dir() + "/tools_tampered.bin";
  write_bytes(p, f);
  const Status s = validate_mcap(p);
  ASSERT_FALSE(s.is_ok()) << "expected: " << phrase;
  EXPECT_NE(s.message().find(phrase), std::string::npos) << s.message();
  std::remove(p.c_str());
}

TEST(Validate, AcceptsWhatTheWriterWrites) {
  for (Compression c : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    const Fixture fx = write_file("tools_valid.mcap", c);
    const Status s = validate_mcap(fx.path);
    EXPECT_TRUE(s.is_ok()) << s.message();
  }
}

// Files written without CRCs, so each tampering is found by the consistency checks themselves.
TEST(Validate, FindsSummaryThatDisagreesWithTheData) {
  const Fixture fx = write_file("tools_nocrc.mcap", Compression::kNone, false);
  const Bytes f = read_file(fx.path);
  const std::size_t data_end = find_record(f, Opcode::kDataEnd);

  Bytes g = f;
  const std::size_t stats = find_record(g, Opcode::kStatistics, data_end);
  g[stats + 9] += 1;
  expect_invalid(g, "message_count is 201 in the summary but 200 in the data");

  g = f;
  const std::size_t ci = find_record(g, Opcode::kChunkIndex, data_end);
  g[ci + 9 + 16] += 1;  // chunk_start_offset
  expect_invalid(g, "chunk index");

  g = f;
  const std::size_t mi = find_record(g, Opcode::kMessageIndex);
  g[mi + 9 + 6 + 8] += 1;  // first entry's offset
  expect_invalid(g, "does not match the chunk's message");

  g = f;
  const std::size_t so = find_record(g, Opcode::kSummaryOffset, data_end);
  g[so + 9 + 1 + 8] += 1;  // group_length
  expect_invalid(g, "summary offset group");

  g = f;
  const std::size_t chunk = find_record(g, Opcode::kChunk);
  g[chunk + 9] += 1;  // message_start_time
  expect_invalid(g, "says its messages span");
}

TEST(Summarize, CountsChannelsAndChunks) {
  const Fixture fx = write_file("tools_info.mcap", Compression::kZstd);
  FileSummary s;
  ASSERT_TRUE(summarize_mcap(fx.path, s).is_ok());
  EXPECT_TRUE(s.indexed);
  EXPECT_EQ(s.message_count, 200u);
  ASSERT_EQ(s.channels.size(), 2u);
  EXPECT_EQ(s.channels[0].message_count + s.channels[1].message_count, 200u);
  EXPECT_EQ(s.channels[1].message_count, 67u);  // every third message (i % 3 == 0) is on /b
  EXPECT_EQ(s.compression.at("zstd").chunks, fx.messages_after_chunk.size());
  EXPECT_EQ(s.message_start_time, 1000u);
  EXPECT_EQ(s.message_end_time, 1199u);
  EXPECT_EQ(s.metadata_count, 1u);
}

// Cut the file at many points: the recovered file holds exactly the messages of complete chunks.
TEST(Recover, BringsBackEveryCompleteChunkAtEveryCut) {
  for (Compression c : {Compression::kNone, Compression::kZstd}) {
    const Fixture fx = write_file("tools_full.mcap", c);
    const Bytes f = read_file(fx.path);
    McapReader full;
    ASSERT_TRUE(full.open(fx.path).is_ok());
    const auto& chunks = full.chunk_indexes();
    ASSERT_EQ(chunks.size(), fx.messages_after_chunk.size());
    const std::string cut_path = testing::scratch_dir() + "/tools_cut.bin",
                      out = testing::scratch_dir() + "/tools_recovered.mcap";
    for (std::size_t cut = 8; cut <= f.size(); cut += 97) {
      write_bytes(cut_path, Bytes(f.begin(), f.begin() + static_cast<std::ptrdiff_t>(cut)));
      std::uint64_t expected = 0;
      for (std::size_t k = 0; k < chunks.size(); ++k) {
        if (chunks[k].chunk_start_offset + chunks[k].chunk_length <= cut)
          expected = fx.messages_after_chunk[k];
      }
      RecoveryReport report;
      const Status s = recover_mcap(cut_path, out, report);
      ASSERT_TRUE(s.is_ok()) << s.message();
      EXPECT_EQ(report.messages, expected) << "cut at " << cut;
      ASSERT_TRUE(validate_mcap(out).is_ok());
      McapReader r;
      ASSERT_TRUE(r.open(out).is_ok());
      std::uint32_t next = 0;
      ASSERT_TRUE(r.read_messages({}, [&](const MessageEvent& e) {
                     EXPECT_EQ(e.message.sequence, next);
                     EXPECT_EQ(Bytes(e.message.data.begin(), e.message.data.end()),
                               fx.payloads[next]);
                     ++next;
                     return true;
                   }).is_ok());
      EXPECT_EQ(next, expected);
      if (cut < f.size()) {
        EXPECT_FALSE(report.stopped_because.empty());
      }
    }
    std::remove(cut_path.c_str());
    std::remove(out.c_str());
  }
}

TEST(Recover, CompleteFileLosesNothing) {
  const Fixture fx = write_file("tools_whole.mcap", Compression::kLz4);
  const std::string out = testing::scratch_dir() + "/tools_whole_recovered.mcap";
  RecoveryReport report;
  ASSERT_TRUE(recover_mcap(fx.path, out, report).is_ok());
  EXPECT_EQ(report.messages, 200u);
  EXPECT_EQ(report.metadata, 1u);
  EXPECT_EQ(report.chunks, fx.messages_after_chunk.size());
  EXPECT_TRUE(report.stopped_because.empty()) << report.stopped_because;
  std::remove(out.c_str());
}

TEST(Recover, NamesAMissingInput) {
  RecoveryReport report;
  const Status s = recover_mcap("/nonexistent/in.mcap", testing::scratch_dir() + "/x.mcap", report);
  EXPECT_NE(s.message().find("cannot open /nonexistent/in.mcap"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace pivot::logs
