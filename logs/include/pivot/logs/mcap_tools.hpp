// Whole-file operations on MCAP logs: summarise, validate, recover a truncated file, merge.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_records.hpp"
#include "pivot/logs/mcap_writer.hpp"
#include "pivot/logs/status.hpp"

namespace pivot::logs {

struct ChannelSummary {
  Channel channel;
  std::string schema_name;  // empty when schemaless
  std::string schema_encoding;
  std::uint64_t message_count = 0;
};

struct CompressionSummary {
  std::uint64_t chunks = 0;
  std::uint64_t compressed_bytes = 0;
  std::uint64_t uncompressed_bytes = 0;
};

struct FileSummary {
  Header header;
  std::uint64_t file_size = 0;
  bool indexed = false;  // false: the summary was missing and the file was scanned
  std::uint64_t message_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::vector<ChannelSummary> channels;
  std::map<std::string, CompressionSummary> compression;  // by compression name ("" = none)
  std::uint64_t attachment_count = 0;
  std::uint64_t metadata_count = 0;
};

// Channels, schemas, message counts, time range and per-compression chunk sizes of a complete file.
Status summarize_mcap(const std::string& path, FileSummary& out);

// Checks the structure, every CRC (chunks included), the records inside every chunk, and that the
// summary (statistics, chunk, message, attachment and metadata indexes, summary offsets) agrees
// with the data section. Returns the first problem found. Time is linear in the file (plus its
// decompressed chunks); memory is one decompressed chunk plus a little per top-level record.
Status validate_mcap(const std::string& path);
Status validate_mcap(const ByteSource& source, const ReaderOptions& options = {});

struct RecoveryReport {
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;  // complete chunks read from the input
  std::uint64_t schemas = 0;
  std::uint64_t channels = 0;
  std::uint64_t attachments = 0;
  std::uint64_t metadata = 0;
  std::uint64_t good_bytes = 0;  // the input up to here was intact
  std::string stopped_because;   // empty when the input was complete
};

// Copies every intact record of `in` (up to the first truncated or corrupt one) into a complete,
// indexed file at `out`. Chunks are kept whole or dropped whole.
Status recover_mcap(const std::string& in, const std::string& out, RecoveryReport& report);
Status recover_mcap(const ByteSource& in, Sink& out, RecoveryReport& report);

// The MCAP files named by `paths`: a file as it is, a folder as the .mcap files directly in it in
// name order. Errors: a path that does not exist, a folder without .mcap files.
Status expand_mcap_paths(const std::vector<std::string>& paths, std::vector<std::string>& files);

struct MergeReport {
  std::uint64_t inputs = 0, messages = 0, schemas = 0, channels = 0, attachments = 0, metadata = 0;
};

// Merges complete logs into one indexed log at `out`, written as out + ".tmp" and renamed when
// complete. Order: the inputs in the order given; within each, its messages in log-time order (ties
// in file order), then its attachments, then its metadata. So a reader that streams the file sees
// input order, and an indexed reader, which delivers by log time, sees the same order when the
// inputs' time ranges follow one another (datagen shards given in seed order do).
// Deduplicated by content: schemas (name, encoding, data), channels (topic, message encoding,
// metadata and their schema's content), metadata records (name and map). Each output channel's
// sequence numbers count from 0 in the order written. Errors: no inputs, `out` among the inputs,
// an input the indexed reader refuses (its message, with the path: truncated logs need
// `recover_mcap` first), one topic with different channels in two inputs (both named).
Status merge_mcap(const std::vector<std::string>& inputs, const std::string& out,
                  MergeReport& report, const WriterOptions& options = {});

}  // namespace pivot::logs
