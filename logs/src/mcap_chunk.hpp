// Opening a Chunk record (the decompressed-size cap, decompression, the CRC) and a bounds-checked
// walk over the records inside it, shared by the streamed and indexed readers, validate and
// recover.
#pragma once

#include <cstdint>
#include <string_view>

#include "byte_buffer.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_records.hpp"
#include "pivot/logs/status.hpp"

namespace pivot::logs::internal {

// A Chunk record's fields; `compression` and `records` view the record's body.
struct ChunkView {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string_view compression;
  ByteView records;  // as stored (compressed unless `compression` is empty)
};

// Parses the body of the Chunk record that starts at file byte `offset`.
Status parse_chunk_view(ByteView body, std::uint64_t offset, ChunkView& out);
[[nodiscard]] ChunkView chunk_view(const Chunk& chunk);

// Checks `uncompressed_size` against opt.max_chunk_uncompressed_size before anything is allocated,
// decompresses into `scratch` (uncompressed records are used where they lie) and checks the CRC
// when opt.check_crcs. `records` views the result: `scratch` or `chunk.records`.
Status open_chunk(const ChunkView& chunk, std::uint64_t offset, const ReaderOptions& opt,
                  ByteBuffer& scratch, ByteView& records);

// Walks the records of an opened chunk. Every length is checked against the bytes that remain;
// only Schema, Channel, Message and unknown (>= 0x10) opcodes may appear.
class ChunkWalker {
 public:
  ChunkWalker(ByteView records, std::uint64_t chunk_offset)
      : records_(records), chunk_offset_(chunk_offset) {}
  // The next record's opcode, body and offset within the chunk; `done` at the end.
  Status next(std::uint8_t& opcode, ByteView& body, std::uint64_t& pos, bool& done);
  [[nodiscard]] std::uint64_t chunk_offset() const { return chunk_offset_; }

 private:
  ByteView records_;
  std::uint64_t chunk_offset_;
  std::size_t pos_ = 0;
};

// The fixed fields of a Message record body and a view of its data (at least 22 bytes long).
Status parse_message_view(ByteView body, std::uint64_t chunk_offset, MessageView& out);

}  // namespace pivot::logs::internal
