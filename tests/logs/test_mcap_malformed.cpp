// Malformed input: each defect gets an error naming it and its byte offset; exhaustive byte flips
// and truncations never crash, hang or over-allocate (this test runs under ASan and UBSan).
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "byte_buffer.hpp"
#include "mcap_codec.hpp"
#include "mcap_test_util.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_writer.hpp"

namespace pivot::logs {
namespace {

using internal::ByteBuffer;

// A small valid file: one schema, two channels, a few messages, an attachment and metadata.
Bytes small_file(Compression c = Compression::kNone, bool chunked = true) {
  Bytes file;
  MemorySink sink(file);
  McapWriter w;
  WriterOptions o;
  o.compression = c;
  o.chunked = chunked;
  o.chunk_size = 200;
  EXPECT_TRUE(w.open(sink, o).is_ok());
  std::uint16_t s = 0, a = 0, b = 0;
  EXPECT_TRUE(w.add_schema("S", "x", Bytes{1, 2, 3}, s).is_ok());
  EXPECT_TRUE(w.add_channel(s, "/a", "x", {{"k", "v"}}, a).is_ok());
  EXPECT_TRUE(w.add_channel(0, "/b", "x", {}, b).is_ok());
  for (std::uint32_t i = 0; i < 12; ++i) {
    const Bytes data(i * 7, static_cast<std::uint8_t>(i));
    EXPECT_TRUE(w.write({i % 2 ? a : b, i, 100 + i, 100 + i, data}).is_ok());
  }
  EXPECT_TRUE(w.write_attachment({1, 2, "att", "text/plain", Bytes{9, 9, 9}, 0}).is_ok());
  EXPECT_TRUE(w.write_metadata({"meta", {{"a", "b"}}}).is_ok());
  EXPECT_TRUE(w.close().is_ok());
  return file;
}

// Reads a whole file both ways; returns the first error (streamed, then indexed with all messages).
Status read_everything(const Bytes& file, ReaderOptions opt = {}) {
  MemorySource src(file);
  McapStreamReader stream(src, opt);
  Record r;
  bool done = false;
  for (int guard = 0; guard < 100000 && !done; ++guard) PIVOT_RETURN_IF_ERROR(stream.next(r, done));
  if (!done) return Status::error("stream reader did not finish");
  McapReader reader;
  PIVOT_RETURN_IF_ERROR(reader.open(src, opt));
  PIVOT_RETURN_IF_ERROR(reader.read_messages({}, [](const MessageEvent&) { return true; }));
  for (const auto& a : reader.attachment_indexes()) {
    Attachment out;
    PIVOT_RETURN_IF_ERROR(reader.read_attachment(a, out));
  }
  return Status::ok();
}

// Byte offset of the first record with `opcode` at top level.
std::size_t find_record(const Bytes& f, Opcode op, std::size_t from = 8) {
  for (std::size_t pos = from; pos + 9 <= f.size();) {
    if (f[pos] == static_cast<std::uint8_t>(op)) return pos;
    std::uint64_t len = 0;
    std::memcpy(&len, f.data() + pos + 1, 8);
    pos += 9 + len;
  }
  return std::string::npos;
}

void expect_error(const Status& s, const std::string& phrase) {
  ASSERT_FALSE(s.is_ok()) << "expected an error containing \"" << phrase << "\"";
  EXPECT_NE(s.message().find(phrase), std::string::npos) << s.message();
}

TEST(Malformed, ValidFileReads) { EXPECT_TRUE(read_everything(small_file()).is_ok()); }

TEST(Malformed, BadMagic) {
  Bytes f = small_file();
  f[1] = 'X';
  expect_error(read_everything(f), "bad magic at byte 0");
  expect_error(read_everything(Bytes{0x89, 'M'}), "shorter than the magic");
}

TEST(Malformed, TruncatedRecordNamesItsOffset) {
  const Bytes f = small_file();
  const std::size_t chunk = find_record(f, Opcode::kChunk);
  Bytes cut(f.begin(), f.begin() + static_cast<std::ptrdiff_t>(chunk + 20));
  MemorySource src(cut);
  McapStreamReader s(src);
  Record r;
  bool done = false;
  Status st;
  while ((st = s.next(r, done)).is_ok() && !done) {
  }
  expect_error(st, "at byte " + std::to_string(chunk));
  expect_error(st, "past the end of the file");
  // Cut inside the footer: the indexed reader finds no closing magic.
  Bytes no_footer(f.begin(), f.end() - 30);
  MemorySource short_src(no_footer);
  McapReader reader;
  expect_error(reader.open(short_src),
               "bad closing magic at byte " + std::to_string(no_footer.size() - 8));
}

TEST(Malformed, LengthPastTheEnd) {
  Bytes f = small_file();
  const std::size_t at = find_record(f, Opcode::kMetadata);
  const std::uint64_t huge = 1ull << 40;
  std::memcpy(f.data() + at + 1, &huge, 8);
  expect_error(read_everything(f), "record at byte " + std::to_string(at) +
                                       " (opcode 12) has length 1099511627776, past the end");
}

TEST(Malformed, FieldLengthPastTheRecord) {
  Bytes f = small_file();
  const std::size_t at = find_record(f, Opcode::kMetadata);
  const std::uint32_t huge = 0xFFFFFFF0u;
  std::memcpy(f.data() + at + 9, &huge, 4);  // the name's length
  expect_error(read_everything(f), "Metadata.name at byte " + std::to_string(at + 13) +
                                       ": length 4294967280 runs past the end of the record");
}

TEST(Malformed, BadChunkCrc) {
  Bytes f = small_file();
  const std::size_t at = find_record(f, Opcode::kChunk);
  f[f.size() > at + 80 ? at + 80 : at + 60] ^= 0x01;  // inside the records of the first chunk
  expect_error(read_everything(f), "chunk CRC mismatch in chunk at byte " + std::to_string(at));
}

TEST(Malformed, BadDataSectionCrc) {
  Bytes f = small_file(Compression::kNone, false);
  const std::size_t at = find_record(f, Opcode::kMetadata);
  f[at + 13] ^= 0x20;  // 'm' of the name becomes 'M'
  expect_error(read_everything(f), "data section CRC mismatch");
}

TEST(Malformed, BadSummaryCrc) {
  Bytes f = small_file();
  const std::size_t at = find_record(f, Opcode::kDataEnd);
  const std::size_t stats = find_record(f, Opcode::kStatistics, at);
  f[stats + 9] ^= 0x01;  // message_count
  MemorySource src(f);
  McapReader r;
  expect_error(r.open(src), "summary CRC mismatch");
}

TEST(Malformed, BadAttachmentCrc) {
  Bytes f = small_file();
  const std::size_t at = find_record(f, Opcode::kAttachment);
  f[at + 9] ^= 0x01;  // log_time
  expect_error(read_everything(f), "attachment \"att\" CRC mismatch at byte " + std::to_string(at));
}

TEST(Malformed, UnknownCompression) {
  Bytes f = small_file(Compression::kZstd);
  const std::size_t at = find_record(f, Opcode::kChunk);
  // The compression string follows three u64, a u32 and its u32 length.
  ASSERT_EQ(std::memcmp(f.data() + at + 9 + 28 + 4, "zstd", 4), 0);
  f[at + 9 + 28 + 4 + 3] = 'x';
  ReaderOptions no_crc;
  no_crc.check_crcs = false;
  expect_error(read_everything(f, no_crc),
               "unknown compression \"zstx\" in chunk at byte " + std::to_string(at));
}

TEST(Malformed, AbsurdUncompressedSize) {
  Bytes f = small_file(Compression::kZstd);
  const std::size_t at = find_record(f, Opcode::kChunk);
  const std::uint64_t absurd = 1ull << 50;
  std::memcpy(f.data() + at + 9 + 16, &absurd, 8);
  ReaderOptions no_crc;
  no_crc.check_crcs = false;
  expect_error(read_everything(f, no_crc),
               "absurd uncompressed_size 1125899906842624 in chunk at byte " + std::to_string(at));
}

TEST(Malformed, CorruptCompressedData) {
  for (Compression c : {Compression::kZstd, Compression::kLz4}) {
    Bytes f = small_file(c);
    const std::size_t at = find_record(f, Opcode::kChunk);
    for (std::size_t k = at + 60; k < at + 70; ++k) f[k] ^= 0x5A;  // past the chunk header
    ReaderOptions no_crc;
    no_crc.check_crcs = false;
    const Status s = read_everything(f, no_crc);
    ASSERT_FALSE(s.is_ok());
    EXPECT_NE(s.message().find("in chunk at byte " + std::to_string(at)), std::string::npos)
        << s.message();
  }
}

TEST(Malformed, DuplicateSchemaIdWithOtherContent) {
  ByteBuffer b;
  b.put_bytes(kMcapMagic, 8);
  internal::encode_record(b, Header{"", "t"});
  internal::encode_record(b, Schema{1, "A", "x", {1}});
  const std::size_t second = b.size();
  internal::encode_record(b, Schema{1, "B", "x", {2}});
  internal::encode_record(b, DataEnd{0});
  internal::encode_record(b, Footer{0, 0, 0});
  b.put_bytes(kMcapMagic, 8);
  const Bytes f(b.data(), b.data() + b.size());
  expect_error(read_everything(f), "duplicate schema id 1 at byte " + std::to_string(second));
}

TEST(Malformed, UnknownRecordsAndTrailingFieldsAreSkipped) {
  ByteBuffer b;
  b.put_bytes(kMcapMagic, 8);
  internal::encode_record(b, Header{"", "t"});
  internal::encode_record(b, UnknownRecord{0x80, {1, 2, 3, 4}});
  // A Channel with 5 unknown trailing bytes.
  ByteBuffer ch;
  internal::encode_record(ch, Channel{1, 0, "/t", "x", {}});
  std::uint64_t len = 0;
  std::memcpy(&len, ch.data() + 1, 8);
  len += 5;
  std::memcpy(ch.data() + 1, &len, 8);
  ch.put_bytes("\0\0\0\0\0", 5);
  b.put_bytes(ch.data(), ch.size());
  internal::encode_message(b, {1, 0, 5, 5, Bytes{7}});
  internal::encode_record(b, DataEnd{0});
  internal::encode_record(b, Footer{0, 0, 0});
  b.put_bytes(kMcapMagic, 8);
  const Bytes f(b.data(), b.data() + b.size());
  ASSERT_TRUE(read_everything(f).is_ok());
  MemorySource src(f);
  McapReader r;
  ASSERT_TRUE(r.open(src).is_ok());
  EXPECT_EQ(r.channels().at(1).topic, "/t");
  int n = 0;
  ASSERT_TRUE(r.read_messages({}, [&](const MessageEvent& e) {
                 return n += e.message.data[0], true;
               }).is_ok());
  EXPECT_EQ(n, 7);
}

// Every single-byte flip and every truncation of small files of each compression: an error or a
// successful read, never a crash; the allocation limit keeps absurd sizes from being honoured.
TEST(Malformed, ExhaustiveFlipsAndTruncationsNeverCrash) {
  ReaderOptions tight;
  tight.max_record_size = 1 << 20;
  tight.max_chunk_uncompressed_size = 1 << 20;
  for (Compression c : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    for (bool check : {true, false}) {
      tight.check_crcs = check;
      const Bytes f = small_file(c);
      int errors = 0;
      for (std::size_t i = 0; i < f.size(); ++i) {
        Bytes g = f;
        g[i] ^= 0xFF;
        errors += !read_everything(g, tight).is_ok();
        Bytes cut(f.begin(), f.begin() + static_cast<std::ptrdiff_t>(i));
        EXPECT_FALSE(read_everything(cut, tight).is_ok()) << "truncated at " << i;
      }
      if (check) {
        EXPECT_GT(errors, static_cast<int>(f.size() * 9 / 10));  // CRCs catch almost every flip
      }
    }
  }
}

TEST(Malformed, RandomMultiByteCorruptionNeverCrashes) {
  std::mt19937 rng(1234);
  ReaderOptions tight;
  tight.max_record_size = 1 << 20;
  tight.max_chunk_uncompressed_size = 1 << 20;
  tight.check_crcs = false;
  const Bytes f = small_file(Compression::kZstd, true);
  std::uniform_int_distribution<std::size_t> pos(0, f.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255), count(1, 16);
  for (int trial = 0; trial < 3000; ++trial) {
    Bytes g = f;
    for (int k = count(rng); k > 0; --k) g[pos(rng)] = static_cast<std::uint8_t>(byte(rng));
    (void)read_everything(g, tight);
  }
  SUCCEED();
}

}  // namespace
}  // namespace pivot::logs
