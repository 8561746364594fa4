// MCAP readers: a streamed reader that yields every record in file order (chunks expanded), and an
// indexed reader that uses the summary section for topic and time-range queries in log-time order.
// Every problem in the file (bad magic, truncation, lengths past the end, CRC mismatches, unknown
// compression, duplicate ids, absurd sizes) is a Status naming it and its byte offset; no input can
// make them crash or hang. Every length in the file is bounded by the bytes that remain, so memory
// is bounded by the file's size plus what ReaderOptions allows for decompressed chunks.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pivot/logs/mcap_records.hpp"
#include "pivot/logs/status.hpp"

namespace pivot::logs {

namespace internal {
class ByteBuffer;
}  // namespace internal

// Random-access bytes: a file (pread) or memory.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  [[nodiscard]] virtual std::uint64_t size() const = 0;
  // Reads exactly `size` bytes at `offset` (the caller checked the range).
  virtual Status read(std::uint64_t offset, std::size_t size, std::uint8_t* out) const = 0;
};

class FileSource final : public ByteSource {
 public:
  FileSource() = default;
  ~FileSource() override;
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;
  Status open(const std::string& path);
  [[nodiscard]] std::uint64_t size() const override { return size_; }
  Status read(std::uint64_t offset, std::size_t size, std::uint8_t* out) const override;

 private:
  int fd_ = -1;
  std::uint64_t size_ = 0;
  std::string path_;
};

// Reads caller-owned memory that must outlive the source.
class MemorySource final : public ByteSource {
 public:
  explicit MemorySource(ByteView bytes) : bytes_(bytes) {}
  [[nodiscard]] std::uint64_t size() const override { return bytes_.size(); }
  Status read(std::uint64_t offset, std::size_t size, std::uint8_t* out) const override;

 private:
  ByteView bytes_;
};

struct ReaderOptions {
  bool check_crcs = true;                      // chunk, data-section, summary and attachment CRCs
  std::uint64_t max_record_size = 1ull << 32;  // larger records are refused as absurd
  // A chunk is decompressed whole: one whose uncompressed_size is larger is refused (256 MiB).
  std::uint64_t max_chunk_uncompressed_size = 1ull << 28;
  // McapReader::read_messages in log-time order holds every chunk that overlaps in time with the
  // one being delivered; more decompressed bytes than this at once is an error naming the chunks
  // (read in file order instead). 512 MiB.
  std::uint64_t max_merge_bytes = 1ull << 29;
};

// Streams every record in file order. With expand_chunks, a Chunk is replaced by the records it
// holds (checked against its CRC) and MessageIndex records are still returned (callers skip them).
// Not copyable; holds the source by reference.
class McapStreamReader {
 public:
  McapStreamReader(const ByteSource& source, ReaderOptions options = {}, bool expand_chunks = true);
  ~McapStreamReader();
  McapStreamReader(const McapStreamReader&) = delete;
  McapStreamReader& operator=(const McapStreamReader&) = delete;

  // Next record into `record`; `done` turns true after the footer and closing magic (or, for a
  // file that ends exactly after a record with no footer, when `allow_truncated`).
  Status next(Record& record, bool& done);
  // Offset in the file of the record last returned (for records inside a chunk: the chunk's).
  [[nodiscard]] std::uint64_t record_offset() const;
  // Offset just past the last top-level record fully read (where a recovery stops).
  [[nodiscard]] std::uint64_t good_offset() const;
  // Chunks read whole and checked so far.
  [[nodiscard]] std::uint64_t chunks_read() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

// Log-time order merges chunks that overlap in time (ties in file order); file order reads one
// chunk at a time, in bounded memory whatever the file.
enum class MessageOrder { kLogTime, kFile };

struct ReadMessagesOptions {
  std::vector<std::string> topics;      // empty: all
  std::uint64_t start_time = 0;         // log time, inclusive
  std::uint64_t end_time = UINT64_MAX;  // log time, exclusive
  MessageOrder order = MessageOrder::kLogTime;
};

// A message as delivered by McapReader, without copying its bytes: the view and the references
// stay valid during the callback only.
struct MessageEvent {
  const MessageView& message;
  const Channel& channel;
  const Schema* schema;  // null for schemaless channels
};

// Reads a complete file through its summary (or, without one, a full scan that keeps only the
// schemas, channels, where each chunk is and where each message outside a chunk is). A summary that
// repeats channels but not their schemas is completed from the data section. Chunks are loaded one
// at a time as the messages are delivered. Not copyable.
class McapReader {
 public:
  McapReader() = default;
  ~McapReader();
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;

  Status open(const std::string& path, ReaderOptions options = {});
  // Reads a caller-owned source that must outlive the reader.
  Status open(const ByteSource& source, ReaderOptions options = {});

  [[nodiscard]] const Header& header() const { return header_; }
  [[nodiscard]] bool has_summary() const { return has_summary_; }
  [[nodiscard]] const std::map<std::uint16_t, Schema>& schemas() const { return schemas_; }
  [[nodiscard]] const std::map<std::uint16_t, Channel>& channels() const { return channels_; }
  [[nodiscard]] const std::optional<Statistics>& statistics() const { return statistics_; }
  [[nodiscard]] const std::vector<ChunkIndex>& chunk_indexes() const { return chunk_indexes_; }
  [[nodiscard]] const std::vector<AttachmentIndex>& attachment_indexes() const {
    return attachment_indexes_;
  }
  [[nodiscard]] const std::vector<MetadataIndex>& metadata_indexes() const {
    return metadata_indexes_;
  }

  // Calls `on_message` for each message that matches, in `options.order`; returning false from it
  // stops early.
  Status read_messages(const ReadMessagesOptions& options,
                       const std::function<bool(const MessageEvent&)>& on_message) const;
  Status read_attachment(const AttachmentIndex& index, Attachment& out) const;
  Status read_metadata(const MetadataIndex& index, Metadata& out) const;

 private:
  // A message outside any chunk, found by the scan.
  struct LooseMessage {
    std::uint64_t log_time = 0;
    std::uint64_t offset = 0;  // of the record
    std::uint64_t length = 0;  // of the body
    std::uint16_t channel_id = 0;
  };
  struct Selection;

  Status load_summary();
  Status scan(bool keep_messages);
  Status scan_chunk(const Chunk& chunk, std::uint64_t offset, std::uint64_t length,
                    bool keep_messages, internal::ByteBuffer& scratch);
  Status check_channel_schemas() const;
  Status add_schema(Schema schema, std::uint64_t offset);
  Status add_channel(Channel channel, std::uint64_t offset);
  Status read_in_file_order(const Selection& sel,
                            const std::function<bool(const MessageEvent&)>& on_message) const;
  Status read_in_log_time_order(const Selection& sel,
                                const std::function<bool(const MessageEvent&)>& on_message) const;

  std::unique_ptr<ByteSource> owned_;
  const ByteSource* source_ = nullptr;
  ReaderOptions options_;
  Header header_;
  bool has_summary_ = false;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::optional<Statistics> statistics_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  // Where the messages are, for reading: the summary's chunk indexes or, after a scan, chunk
  // indexes made from the chunks themselves (times from their messages) and the messages outside
  // chunks.
  std::vector<ChunkIndex> scanned_chunks_;
  std::vector<LooseMessage> loose_messages_;
  bool read_from_scan_ = false;
};

}  // namespace pivot::logs
