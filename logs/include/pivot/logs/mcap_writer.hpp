// MCAP writer: header, schemas, channels, messages in (optionally compressed) chunks with a message
// index per channel after each chunk, attachments, metadata, and the summary section with offsets
// and CRCs. Completed chunks are handed to the sink as they close, so a process killed mid-run
// leaves a file whose completed chunks `recover_mcap` brings back.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "pivot/logs/mcap_records.hpp"
#include "pivot/logs/status.hpp"

namespace pivot::logs {

// Where the writer's bytes go. write() is called with whole records or whole chunks.
class Sink {
 public:
  virtual ~Sink() = default;
  virtual Status write(const std::uint8_t* data, std::size_t size) = 0;
  // Called once by McapWriter::close(): make everything durable (file sinks fsync when asked).
  virtual Status finish() = 0;
};

// A file, written with write(2) so every handed-over byte is in the kernel at once (survives
// SIGKILL).
class FileSink final : public Sink {
 public:
  FileSink() = default;
  ~FileSink() override;
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;

  // Creates or truncates `path`. `sync_on_finish` fsyncs at the end (survives power loss).
  Status open(const std::string& path, bool sync_on_finish = false);
  Status write(const std::uint8_t* data, std::size_t size) override;
  Status finish() override;

 private:
  int fd_ = -1;
  bool sync_ = false;
  std::string path_;
};

// Appends to a byte vector (tests, benchmarks, in-memory logs).
class MemorySink final : public Sink {
 public:
  explicit MemorySink(Bytes& out) : out_(out) {}
  Status write(const std::uint8_t* data, std::size_t size) override {
    out_.insert(out_.end(), data, data + size);
    return Status::ok();
  }
  Status finish() override { return Status::ok(); }

 private:
  Bytes& out_;
};

struct WriterOptions {
  std::string profile;  // MCAP profile; pivot's logs leave it empty
  std::string library = "pivot";
  bool chunked = true;                 // messages, schemas and channels go into chunks
  std::uint64_t chunk_size = 1 << 20;  // a chunk closes once its records reach this many bytes
  Compression compression = Compression::kZstd;
  int compression_level = 0;    // 0: the library's fast default (zstd 1, lz4 fast)
  bool message_indexes = true;  // one MessageIndex per channel after each chunk
  bool chunk_indexes = true;
  bool attachment_indexes = true;
  bool metadata_indexes = true;
  bool statistics = true;
  bool repeat_schemas = true;  // schemas again in the summary
  bool repeat_channels = true;
  bool summary_offsets = true;
  bool crcs = true;  // chunk, data-section, summary and attachment CRCs (0 when off)
  // Called after each chunk (and its message indexes) reached the sink: messages written so far.
  std::function<void(std::uint64_t chunks, std::uint64_t messages)> on_chunk_written;
};

// Writes one MCAP file. Not copyable or movable (holds buffers and the sink's position).
// Errors from the sink are sticky: after one, every call returns it.
class McapWriter {
 public:
  McapWriter();
  ~McapWriter();  // closes the file if close() was not called, ignoring errors
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  Status open(const std::string& path, WriterOptions options = {});
  // Writes to a caller-owned sink that must outlive the writer.
  Status open(Sink& sink, WriterOptions options = {});

  // Registers a schema; ids start at 1. Identical (name, encoding, data) returns the same id.
  Status add_schema(std::string_view name, std::string_view encoding, ByteView data,
                    std::uint16_t& id);
  // Registers a channel on a registered schema (0: none); ids start at 1. Topics must be unique.
  Status add_channel(std::uint16_t schema_id, std::string_view topic,
                     std::string_view message_encoding, const KeyValueMap& metadata,
                     std::uint16_t& id);
  Status write(const MessageView& message);
  Status write_attachment(const Attachment& attachment);
  Status write_metadata(const Metadata& metadata);
  // Closes the open chunk, writes DataEnd, the summary and the footer; the file is complete.
  Status close();

  [[nodiscard]] bool is_open() const;
  [[nodiscard]] const Statistics& statistics() const;
  [[nodiscard]] std::uint64_t bytes_written() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace pivot::logs
