// MCAP readers: a streamed reader that yields every record in file order (chunks expanded), and an
// indexed reader that uses the summary section for topic and time-range queries in log-time order.
// Every problem in the file (bad magic, truncation, lengths past the end, CRC mismatches, unknown
// compression, duplicate ids, absurd sizes) is a Status naming it and its byte offset; no input can
// make them crash, hang or allocate more than ReaderOptions allows.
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
  std::uint64_t max_chunk_uncompressed_size = 1ull << 30;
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

struct ReadMessagesOptions {
  std::vector<std::string> topics;      // empty: all
  std::uint64_t start_time = 0;         // log time, inclusive
  std::uint64_t end_time = UINT64_MAX;  // log time, exclusive
};

// A message as delivered by McapReader, without copying its bytes: the view and the references
// stay valid during the callback only.
struct MessageEvent {
  const MessageView& message;
  const Channel& channel;
  const Schema* schema;  // null for schemaless channels
};

// Reads a complete file through its summary (or, without one, a full scan). Not copyable.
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

  // Calls `on_message` for each message that matches, in log-time order (ties in file order);
  // returning false from it stops early.
  Status read_messages(const ReadMessagesOptions& options,
                       const std::function<bool(const MessageEvent&)>& on_message) const;
  Status read_attachment(const AttachmentIndex& index, Attachment& out) const;
  Status read_metadata(const MetadataIndex& index, Metadata& out) const;

 private:
  Status load_summary();
  Status scan_without_summary();
  Status add_schema(Schema schema, std::uint64_t offset);
  Status add_channel(Channel channel, std::uint64_t offset);
  Status read_indexed(const ReadMessagesOptions& options,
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
  std::vector<Message> scanned_messages_;  // only for files without a chunk index
};

}  // namespace pivot::logs
