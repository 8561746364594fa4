#include "mcap_chunk.hpp"

#include <cstdio>
#include <cstring>
#include <string>

#include "compression.hpp"
#include "mcap_codec.hpp"
#include "pivot/logs/crc32.hpp"

namespace pivot::logs::internal {

namespace {

std::string in_chunk(std::uint64_t offset) { return " in chunk at byte " + std::to_string(offset); }

std::string hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

}  // namespace

Status parse_chunk_view(ByteView body, std::uint64_t offset, ChunkView& out) {
  Cursor c(body, offset + kRecordPrefix, "Chunk");
  PIVOT_RETURN_IF_ERROR(c.u64(out.message_start_time, "message_start_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(out.message_end_time, "message_end_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(out.uncompressed_size, "uncompressed_size"));
  PIVOT_RETURN_IF_ERROR(c.u32(out.uncompressed_crc, "uncompressed_crc"));
  std::uint32_t name_size = 0;
  PIVOT_RETURN_IF_ERROR(c.u32(name_size, "compression"));
  if (name_size > c.remaining()) {
    return c.fail("compression", "length " + std::to_string(name_size) +
                                     " runs past the end of the record (" +
                                     std::to_string(c.remaining()) + " bytes left)");
  }
  const std::size_t name_at = body.size() - c.remaining();
  out.compression = {reinterpret_cast<const char*>(body.data() + name_at), name_size};
  Cursor rest(body.subspan(name_at + name_size), offset + kRecordPrefix + name_at + name_size,
              "Chunk");
  std::uint64_t size = 0;
  PIVOT_RETURN_IF_ERROR(rest.u64(size, "records"));
  if (size > rest.remaining()) {
    return rest.fail("records", "length " + std::to_string(size) +
                                    " runs past the end of the record (" +
                                    std::to_string(rest.remaining()) + " bytes left)");
  }
  out.records = body.subspan(body.size() - rest.remaining(), static_cast<std::size_t>(size));
  return Status::ok();
}

ChunkView chunk_view(const Chunk& c) {
  return {c.message_start_time, c.message_end_time, c.uncompressed_size,
          c.uncompressed_crc,   c.compression,      {c.records.data(), c.records.size()}};
}

Status open_chunk(const ChunkView& c, std::uint64_t offset, const ReaderOptions& opt,
                  ByteBuffer& scratch, ByteView& records) {
  if (c.uncompressed_size > opt.max_chunk_uncompressed_size) {
    return Status::error("absurd uncompressed_size " + std::to_string(c.uncompressed_size) +
                         in_chunk(offset) + " (limit " +
                         std::to_string(opt.max_chunk_uncompressed_size) +
                         ", ReaderOptions::max_chunk_uncompressed_size)");
  }
  if (c.compression.empty()) {
    if (c.records.size() != c.uncompressed_size) {
      return Status::error("uncompressed chunk holds " + std::to_string(c.records.size()) +
                           " bytes but says " + std::to_string(c.uncompressed_size) +
                           in_chunk(offset));
    }
    records = c.records;
  } else {
    PIVOT_RETURN_IF_ERROR(
        decompress(c.compression, c.records, c.uncompressed_size, scratch, offset));
    records = {scratch.data(), scratch.size()};
  }
  if (opt.check_crcs && c.uncompressed_crc != 0) {
    const std::uint32_t got = crc32(records.data(), records.size());
    if (got != c.uncompressed_crc) {
      return Status::error("chunk CRC mismatch" + in_chunk(offset) + ": file says " +
                           hex(c.uncompressed_crc) + ", records give " + hex(got));
    }
  }
  return Status::ok();
}

Status ChunkWalker::next(std::uint8_t& opcode, ByteView& body, std::uint64_t& pos, bool& done) {
  done = pos_ == records_.size();
  if (done) return Status::ok();
  const std::size_t left = records_.size() - pos_;
  const std::string where = "record at offset " + std::to_string(pos_) + " of chunk at byte " +
                            std::to_string(chunk_offset_);
  if (left < kRecordPrefix)
    return Status::error(where + " is truncated: " + std::to_string(left) + " bytes left");
  const std::uint8_t op = records_[pos_];
  std::uint64_t len = 0;
  std::memcpy(&len, records_.data() + pos_ + 1, 8);
  if (len > left - kRecordPrefix) {
    return Status::error(where + " has length " + std::to_string(len) + " past the chunk's end (" +
                         std::to_string(left - kRecordPrefix) + " bytes left)");
  }
  if (op != static_cast<std::uint8_t>(Opcode::kSchema) &&
      op != static_cast<std::uint8_t>(Opcode::kChannel) &&
      op != static_cast<std::uint8_t>(Opcode::kMessage) && op < 0x10) {
    return Status::error(where + " has opcode " + std::to_string(op) +
                         ", which may not appear in a chunk");
  }
  opcode = op;
  body = records_.subspan(pos_ + kRecordPrefix, static_cast<std::size_t>(len));
  pos = pos_;
  pos_ += kRecordPrefix + static_cast<std::size_t>(len);
  return Status::ok();
}

Status parse_message_view(ByteView body, std::uint64_t chunk_offset, MessageView& m) {
  if (body.size() < 22) {
    return Status::error("Message" + in_chunk(chunk_offset) + " is " + std::to_string(body.size()) +
                         " bytes long, shorter than its 22 bytes of fixed fields");
  }
  std::memcpy(&m.channel_id, body.data(), 2);
  std::memcpy(&m.sequence, body.data() + 2, 4);
  std::memcpy(&m.log_time, body.data() + 6, 8);
  std::memcpy(&m.publish_time, body.data() + 14, 8);
  m.data = body.subspan(22);
  return Status::ok();
}

}  // namespace pivot::logs::internal
