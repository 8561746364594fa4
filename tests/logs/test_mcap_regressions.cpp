// The regression inputs in ../shared/regressions/mcap and mcap-manual (files that once crashed,
// hung or exhausted memory): every one goes through every reader, summarize, validate and recover
// under ASan and UBSan, each ending in a one-line error naming the defect (or a valid result),
// quickly and with the sanitizer heap bounded. A file added there without an expectation here
// fails the test.
#include <gtest/gtest.h>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <map>
#include <string>

#include "mcap_test_util.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/mcap_writer.hpp"

// The sanitizer allocator's heap (it only grows): an upper bound on what any one file took.
extern "C" std::size_t __sanitizer_get_heap_size() __attribute__((weak));

namespace pivot::logs {
namespace {

namespace fs = std::filesystem;

// What validate says about each file; "" means valid.
const std::map<std::string, std::string>& expected_validate() {
  static const std::map<std::string, std::string> k = {
      {"allocation-size-too-big-1-validate.mcap",
       "record at offset 1681390 of chunk at byte 30 has length 6528029445613899574 past the "
       "chunk's end"},
      {"allocation-size-too-big-2-validate.mcap",
       "record at offset 1400620 of chunk at byte 30 has length 7208554563597170199 past the "
       "chunk's end"},
      {"allocation-size-too-big-3-validate.mcap",
       "absurd uncompressed_size 1099511627776 in chunk at byte 812641 (limit 268435456"},
      {"blowup-1-recover.mcap", "absurd uncompressed_size 1073741824 in chunk at byte 665945"},
      {"hang-1-validate.mcap", "absurd uncompressed_size 18446744073709551607 in chunk at byte 30"},
      {"hang-2-validate.mcap",
       "record at offset 0 of chunk at byte 25 has length 18446744073709551607 past the chunk's "
       "end (106 bytes left)"},
      {"heap-buffer-overflow-1-validate.mcap",
       "record at offset 251 of chunk at byte 25 has length 655385 past the chunk's end"},
      {"heap-buffer-overflow-2-validate.mcap",
       "record at offset 636216 of chunk at byte 30 is truncated: 4 bytes left"},
      {"heap-buffer-overflow-3-validate.mcap",
       "record at offset 0 of chunk at byte 30 is truncated: 8 bytes left"},
      {"out-of-memory-1-validate.mcap",
       "record at offset 1400620 of chunk at byte 30 is truncated: 6 bytes left"},
      {"out-of-memory-2-validate.mcap", "chunk CRC mismatch in chunk at byte 25"},
      {"out-of-memory-3-validate.mcap",
       "record at offset 319 of chunk at byte 25 has length 554050781209 past the chunk's end"},
      {"ubsan-pointer-overflow-1-validate.mcap",
       "record at offset 636216 of chunk at byte 30 has length 13148890341298846075 past the "
       "chunk's end"},
      {"ubsan-pointer-overflow-2-validate.mcap",
       "record at offset 70 of chunk at byte 28 is truncated: 4 bytes left"},
      {"ubsan-pointer-overflow-3-validate.mcap", "chunk CRC mismatch in chunk at byte 30"},
      {"bomb_zstd_1chunk.mcap", "absurd uncompressed_size 1073741824 in chunk at byte 63"},
      {"bomb_zstd_6chunks_summary.mcap", "absurd uncompressed_size 1073741824 in chunk at byte 63"},
      {"cat_invalid_utf8_message.mcap", ""},  // valid MCAP; its message is bad protobuf
      {"chunkcrc_bad_dataend_zero.mcap", "chunk CRC mismatch in chunk at byte 25"},
      {"lz4_usize_40g.mcap", "absurd uncompressed_size 42949672960 in chunk at byte 60"},
      {"push3_none_chunkcrc_bad.mcap", "chunk CRC mismatch in chunk at byte 30"},
      {"scale64m_40_nosum.mcap", ""},  // 40 chunks of 64 MiB each: valid, read one at a time
      {"scale64m_40_sum.mcap", ""},
      {"validate_inner_overread.mcap",
       "record at offset 0 of chunk at byte 60 has length 1000000 past the chunk's end"},
      {"validate_inner_trailing3.mcap",
       "record at offset 36 of chunk at byte 60 is truncated: 3 bytes left"},
      {"zstd_usize_2p62.mcap", "absurd uncompressed_size 4611686018427387904 in chunk at byte 60"},
      {"zstd_usize_2p63p1.mcap",
       "absurd uncompressed_size 9223372036854775809 in chunk at byte 60"},
  };
  return k;
}

void expect_one_line(const Status& s, const char* what) {
  if (!s.is_ok()) {
    EXPECT_FALSE(s.message().empty()) << what;
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << what << ": " << s.message();
  }
}

// Streams the whole file; returns the first error.
Status stream_all(const std::string& path) {
  FileSource src;
  PIVOT_RETURN_IF_ERROR(src.open(path));
  McapStreamReader reader(src);
  Record r;
  bool done = false;
  while (!done) PIVOT_RETURN_IF_ERROR(reader.next(r, done));
  return Status::ok();
}

// Opens the file through its summary and reads every message, attachment and metadata record.
Status read_indexed(const std::string& path, MessageOrder order) {
  McapReader reader;
  PIVOT_RETURN_IF_ERROR(reader.open(path));
  ReadMessagesOptions o;
  o.order = order;
  PIVOT_RETURN_IF_ERROR(reader.read_messages(o, [](const MessageEvent&) { return true; }));
  for (const AttachmentIndex& a : reader.attachment_indexes()) {
    Attachment out;
    PIVOT_RETURN_IF_ERROR(reader.read_attachment(a, out));
  }
  for (const MetadataIndex& m : reader.metadata_indexes()) {
    Metadata out;
    PIVOT_RETURN_IF_ERROR(reader.read_metadata(m, out));
  }
  return Status::ok();
}

TEST(McapRegressions, EveryInputEndsInOneLineQuicklyInBoundedMemory) {
  const fs::path root = fs::path(PIVOT_SHARED_DIR) / "regressions";
  if (!fs::exists(root / "mcap"))
    GTEST_SKIP() << "regression inputs not found at " << root << " (a user's clone)";
  int files = 0;
  for (const char* folder : {"mcap", "mcap-manual"}) {
    for (const auto& entry : fs::directory_iterator(root / folder)) {
      const std::string name = entry.path().filename().string();
      const std::string path = entry.path().string();
      SCOPED_TRACE(name);
      const auto want = expected_validate().find(name);
      ASSERT_NE(want, expected_validate().end()) << "no expectation for " << name;
      const auto t0 = std::chrono::steady_clock::now();

      const Status v = validate_mcap(path);
      if (want->second.empty()) {
        EXPECT_TRUE(v.is_ok()) << v.message();
      } else {
        ASSERT_FALSE(v.is_ok()) << "validate said valid";
        EXPECT_NE(v.message().find(want->second), std::string::npos) << v.message();
      }
      // The streamed reader finds the same first problem; recovery stops there.
      const Status s = stream_all(path);
      EXPECT_EQ(s.is_ok(), want->second.empty()) << s.message();
      if (!want->second.empty()) {
        EXPECT_NE(s.message().find(want->second), std::string::npos) << s.message();
      }
      RecoveryReport report;
      const std::string out = testing::scratch_dir() + "/regression_recovered.mcap";
      const Status r = recover_mcap(path, out, report);
      ASSERT_TRUE(r.is_ok()) << r.message();
      EXPECT_NE(report.stopped_because.find(want->second), std::string::npos)
          << report.stopped_because;
      EXPECT_TRUE(validate_mcap(out).is_ok()) << "the recovered file is valid";
      // The indexed reader and summarize: a valid result or one line.
      for (MessageOrder order : {MessageOrder::kLogTime, MessageOrder::kFile})
        expect_one_line(read_indexed(path, order), "indexed");
      FileSummary summary;
      expect_one_line(summarize_mcap(path, summary), "summarize");
      expect_one_line(v, "validate");

      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      // 2.5 GiB of valid chunks in the scale files, a few kilobytes elsewhere (under ASan).
      EXPECT_LT(seconds, name.rfind("scale", 0) == 0 ? 60.0 : 2.0);
      if (__sanitizer_get_heap_size) {
        // Chunks are held one at a time (64 MiB in the scale files) plus ASan's quarantine.
        EXPECT_LT(__sanitizer_get_heap_size(), std::size_t{1} << 30);
      }
      ++files;
    }
  }
  EXPECT_EQ(files, static_cast<int>(expected_validate().size()));
}

// Chunks whose log times overlap are merged; past ReaderOptions::max_merge_bytes the reader says
// so instead of holding them all. Chunks that only touch (the next starts where the last ends, ties
// in file order) are read one at a time.
TEST(McapRegressions, OverlappingChunksAreBoundedByMaxMergeBytes) {
  Bytes file;
  MemorySink sink(file);
  McapWriter w;
  WriterOptions o;
  o.chunk_size = 4096;
  ASSERT_TRUE(w.open(sink, o).is_ok());
  std::uint16_t ch = 0;
  ASSERT_TRUE(w.add_channel(0, "/t", "x", {}, ch).is_ok());
  const Bytes data(1000, 7);
  // Times 0, 100, 200, ... then 50, 150, ...: the second half's chunks overlap the first half's.
  for (std::uint64_t i = 0; i < 40; ++i) ASSERT_TRUE(w.write({ch, 0, i * 100, 0, data}).is_ok());
  for (std::uint64_t i = 0; i < 40; ++i)
    ASSERT_TRUE(w.write({ch, 0, i * 100 + 50, 0, data}).is_ok());
  ASSERT_TRUE(w.close().is_ok());
  MemorySource src(file);

  ReaderOptions tight;
  tight.max_merge_bytes = 3 * 4096;
  McapReader reader;
  ASSERT_TRUE(reader.open(src, tight).is_ok());
  ASSERT_GT(reader.chunk_indexes().size(), 8u);
  std::uint64_t last = 0, n = 0;
  const Status s = reader.read_messages({}, [&](const MessageEvent& e) {
    EXPECT_GE(e.message.log_time, last);
    last = e.message.log_time;
    return ++n, true;
  });
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("chunks that overlap in log time would hold more than 12288 bytes"),
            std::string::npos)
      << s.message();
  // In file order the same file reads whole, one chunk at a time.
  ReadMessagesOptions file_order;
  file_order.order = MessageOrder::kFile;
  n = 0;
  ASSERT_TRUE(
      reader.read_messages(file_order, [&](const MessageEvent&) { return ++n, true; }).is_ok());
  EXPECT_EQ(n, 80u);
  // With room for the overlap, log-time order works.
  McapReader roomy;
  ASSERT_TRUE(roomy.open(src).is_ok());
  last = n = 0;
  ASSERT_TRUE(roomy
                  .read_messages({},
                                 [&](const MessageEvent& e) {
                                   EXPECT_GE(e.message.log_time, last);
                                   last = e.message.log_time;
                                   return ++n, true;
                                 })
                  .is_ok());
  EXPECT_EQ(n, 80u);
}

// Chunks that only touch in time are loaded one at a time, so a tight budget still reads them.
TEST(McapRegressions, ChunksInTimeOrderNeedOneChunkOfMemory) {
  Bytes file;
  MemorySink sink(file);
  McapWriter w;
  WriterOptions o;
  o.chunk_size = 4096;
  ASSERT_TRUE(w.open(sink, o).is_ok());
  std::uint16_t ch = 0;
  ASSERT_TRUE(w.add_channel(0, "/t", "x", {}, ch).is_ok());
  const Bytes data(1000, 7);
  for (std::uint64_t i = 0; i < 60; ++i)
    ASSERT_TRUE(w.write({ch, 0, i / 10 * 100, 0, data}).is_ok());  // equal times across chunks
  ASSERT_TRUE(w.close().is_ok());
  MemorySource src(file);
  ReaderOptions tight;
  tight.max_merge_bytes = 4096 + 2048;  // about one chunk
  McapReader reader;
  ASSERT_TRUE(reader.open(src, tight).is_ok());
  std::uint64_t n = 0;
  const Status s = reader.read_messages({}, [&](const MessageEvent&) { return ++n, true; });
  EXPECT_TRUE(s.is_ok()) << s.message();
  EXPECT_EQ(n, 60u);
}

}  // namespace
}  // namespace pivot::logs
