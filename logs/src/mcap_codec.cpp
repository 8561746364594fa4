#include "mcap_codec.hpp"

#include <cstring>
#include <type_traits>

namespace pivot::logs {

std::string_view compression_name(Compression c) {
  switch (c) {
    case Compression::kNone:
      return "";
    case Compression::kLz4:
      return "lz4";
    case Compression::kZstd:
      return "zstd";
  }
  return "";
}

std::string_view record_name(const Record& record) {
  static constexpr std::string_view kNames[] = {
      "Header",        "Footer",        "Schema",     "Channel",         "Message",    "Chunk",
      "MessageIndex",  "ChunkIndex",    "Attachment", "AttachmentIndex", "Statistics", "Metadata",
      "MetadataIndex", "SummaryOffset", "DataEnd",    "Unknown"};
  return kNames[record.index()];
}

}  // namespace pivot::logs

namespace pivot::logs::internal {
namespace {

// Writes opcode and a length placeholder; returns where the length goes.
std::size_t begin_record(ByteBuffer& out, Opcode op) {
  out.put_u8(static_cast<std::uint8_t>(op));
  const std::size_t at = out.size();
  out.put_u64(0);
  return at;
}
void end_record(ByteBuffer& out, std::size_t length_at) {
  out.patch_u64(length_at, out.size() - length_at - 8);
}

void put_string_map(ByteBuffer& out, const KeyValueMap& map) {
  const std::size_t at = out.size();
  out.put_u32(0);
  for (const auto& [k, v] : map) {
    out.put_string(k);
    out.put_string(v);
  }
  out.patch_u32(at, static_cast<std::uint32_t>(out.size() - at - 4));
}
void put_u16_u64_map(ByteBuffer& out, const std::map<std::uint16_t, std::uint64_t>& map) {
  out.put_u32(static_cast<std::uint32_t>(map.size() * 10));
  for (const auto& [k, v] : map) {
    out.put_u16(k);
    out.put_u64(v);
  }
}
void put_bytes32(ByteBuffer& out, const Bytes& b) {
  out.put_u32(static_cast<std::uint32_t>(b.size()));
  out.put_bytes(b.data(), b.size());
}
void put_bytes64(ByteBuffer& out, const Bytes& b) {
  out.put_u64(b.size());
  out.put_bytes(b.data(), b.size());
}

// One encoder per record type; each writes the body only.
void body(ByteBuffer& o, const Header& r) { o.put_string(r.profile), o.put_string(r.library); }
void body(ByteBuffer& o, const Footer& r) {
  o.put_u64(r.summary_start), o.put_u64(r.summary_offset_start), o.put_u32(r.summary_crc);
}
void body(ByteBuffer& o, const Schema& r) {
  o.put_u16(r.id), o.put_string(r.name), o.put_string(r.encoding), put_bytes32(o, r.data);
}
void body(ByteBuffer& o, const Channel& r) {
  o.put_u16(r.id), o.put_u16(r.schema_id), o.put_string(r.topic), o.put_string(r.message_encoding);
  put_string_map(o, r.metadata);
}
void body(ByteBuffer& o, const Message& r) {
  o.put_u16(r.channel_id), o.put_u32(r.sequence), o.put_u64(r.log_time), o.put_u64(r.publish_time);
  o.put_bytes(r.data.data(), r.data.size());
}
void body(ByteBuffer& o, const Chunk& r) {
  o.put_u64(r.message_start_time), o.put_u64(r.message_end_time), o.put_u64(r.uncompressed_size);
  o.put_u32(r.uncompressed_crc), o.put_string(r.compression), put_bytes64(o, r.records);
}
void body(ByteBuffer& o, const MessageIndex& r) {
  o.put_u16(r.channel_id);
  o.put_u32(static_cast<std::uint32_t>(r.records.size() * 16));
  for (const auto& e : r.records) o.put_u64(e.log_time), o.put_u64(e.offset);
}
void body(ByteBuffer& o, const ChunkIndex& r) {
  o.put_u64(r.message_start_time), o.put_u64(r.message_end_time), o.put_u64(r.chunk_start_offset);
  o.put_u64(r.chunk_length), put_u16_u64_map(o, r.message_index_offsets);
  o.put_u64(r.message_index_length), o.put_string(r.compression), o.put_u64(r.compressed_size);
  o.put_u64(r.uncompressed_size);
}
void body(ByteBuffer& o, const Attachment& r) {
  o.put_u64(r.log_time), o.put_u64(r.create_time), o.put_string(r.name), o.put_string(r.media_type);
  put_bytes64(o, r.data);
  o.put_u32(r.crc);
}
void body(ByteBuffer& o, const AttachmentIndex& r) {
  o.put_u64(r.offset), o.put_u64(r.length), o.put_u64(r.log_time), o.put_u64(r.create_time);
  o.put_u64(r.data_size), o.put_string(r.name), o.put_string(r.media_type);
}
void body(ByteBuffer& o, const Statistics& r) {
  o.put_u64(r.message_count), o.put_u16(r.schema_count), o.put_u32(r.channel_count);
  o.put_u32(r.attachment_count), o.put_u32(r.metadata_count), o.put_u32(r.chunk_count);
  o.put_u64(r.message_start_time), o.put_u64(r.message_end_time);
  put_u16_u64_map(o, r.channel_message_counts);
}
void body(ByteBuffer& o, const Metadata& r) { o.put_string(r.name), put_string_map(o, r.metadata); }
void body(ByteBuffer& o, const MetadataIndex& r) {
  o.put_u64(r.offset), o.put_u64(r.length), o.put_string(r.name);
}
void body(ByteBuffer& o, const SummaryOffset& r) {
  o.put_u8(r.group_opcode), o.put_u64(r.group_start), o.put_u64(r.group_length);
}
void body(ByteBuffer& o, const DataEnd& r) { o.put_u32(r.data_section_crc); }
void body(ByteBuffer& o, const UnknownRecord& r) { o.put_bytes(r.data.data(), r.data.size()); }

}  // namespace

Opcode record_opcode(const Record& r) {
  static constexpr std::uint8_t kOps[] = {0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08,
                                          0x09, 0x0A, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F};
  if (const auto* u = std::get_if<UnknownRecord>(&r)) return static_cast<Opcode>(u->opcode);
  return static_cast<Opcode>(kOps[r.index()]);
}

namespace {

// One parser per record type; fields in specification order.
Status parse(Cursor& c, Header& r) {
  PIVOT_RETURN_IF_ERROR(c.string(r.profile, "profile"));
  return c.string(r.library, "library");
}
Status parse(Cursor& c, Footer& r) {
  PIVOT_RETURN_IF_ERROR(c.u64(r.summary_start, "summary_start"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.summary_offset_start, "summary_offset_start"));
  return c.u32(r.summary_crc, "summary_crc");
}
Status parse(Cursor& c, Schema& r) {
  PIVOT_RETURN_IF_ERROR(c.u16(r.id, "id"));
  PIVOT_RETURN_IF_ERROR(c.string(r.name, "name"));
  PIVOT_RETURN_IF_ERROR(c.string(r.encoding, "encoding"));
  return c.bytes32(r.data, "data");
}
Status parse(Cursor& c, Channel& r) {
  PIVOT_RETURN_IF_ERROR(c.u16(r.id, "id"));
  PIVOT_RETURN_IF_ERROR(c.u16(r.schema_id, "schema_id"));
  PIVOT_RETURN_IF_ERROR(c.string(r.topic, "topic"));
  PIVOT_RETURN_IF_ERROR(c.string(r.message_encoding, "message_encoding"));
  return c.string_map(r.metadata, "metadata");
}
Status parse(Cursor& c, Message& r) {
  PIVOT_RETURN_IF_ERROR(c.u16(r.channel_id, "channel_id"));
  PIVOT_RETURN_IF_ERROR(c.u32(r.sequence, "sequence"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.log_time, "log_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.publish_time, "publish_time"));
  return c.rest(r.data);
}
Status parse(Cursor& c, Chunk& r) {
  PIVOT_RETURN_IF_ERROR(c.u64(r.message_start_time, "message_start_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.message_end_time, "message_end_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.uncompressed_size, "uncompressed_size"));
  PIVOT_RETURN_IF_ERROR(c.u32(r.uncompressed_crc, "uncompressed_crc"));
  PIVOT_RETURN_IF_ERROR(c.string(r.compression, "compression"));
  return c.bytes64(r.records, "records");
}
Status parse(Cursor& c, MessageIndex& r) {
  PIVOT_RETURN_IF_ERROR(c.u16(r.channel_id, "channel_id"));
  std::uint32_t n = 0;
  PIVOT_RETURN_IF_ERROR(c.u32(n, "records length"));
  if (n % 16 != 0)
    return c.fail("records", "length " + std::to_string(n) + " is not a multiple of 16");
  if (n > c.remaining())
    return c.fail("records", "length " + std::to_string(n) + " runs past the record");
  r.records.resize(n / 16);
  for (auto& e : r.records) {
    PIVOT_RETURN_IF_ERROR(c.u64(e.log_time, "records.log_time"));
    PIVOT_RETURN_IF_ERROR(c.u64(e.offset, "records.offset"));
  }
  return Status::ok();
}
Status parse(Cursor& c, ChunkIndex& r) {
  PIVOT_RETURN_IF_ERROR(c.u64(r.message_start_time, "message_start_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.message_end_time, "message_end_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.chunk_start_offset, "chunk_start_offset"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.chunk_length, "chunk_length"));
  PIVOT_RETURN_IF_ERROR(c.u16_u64_map(r.message_index_offsets, "message_index_offsets"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.message_index_length, "message_index_length"));
  PIVOT_RETURN_IF_ERROR(c.string(r.compression, "compression"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.compressed_size, "compressed_size"));
  return c.u64(r.uncompressed_size, "uncompressed_size");
}
Status parse(Cursor& c, Attachment& r) {
  PIVOT_RETURN_IF_ERROR(c.u64(r.log_time, "log_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.create_time, "create_time"));
  PIVOT_RETURN_IF_ERROR(c.string(r.name, "name"));
  PIVOT_RETURN_IF_ERROR(c.string(r.media_type, "media_type"));
  PIVOT_RETURN_IF_ERROR(c.bytes64(r.data, "data"));
  return c.u32(r.crc, "crc");
}
Status parse(Cursor& c, AttachmentIndex& r) {
  PIVOT_RETURN_IF_ERROR(c.u64(r.offset, "offset"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.length, "length"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.log_time, "log_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.create_time, "create_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.data_size, "data_size"));
  PIVOT_RETURN_IF_ERROR(c.string(r.name, "name"));
  return c.string(r.media_type, "media_type");
}
Status parse(Cursor& c, Statistics& r) {
  PIVOT_RETURN_IF_ERROR(c.u64(r.message_count, "message_count"));
  PIVOT_RETURN_IF_ERROR(c.u16(r.schema_count, "schema_count"));
  PIVOT_RETURN_IF_ERROR(c.u32(r.channel_count, "channel_count"));
  PIVOT_RETURN_IF_ERROR(c.u32(r.attachment_count, "attachment_count"));
  PIVOT_RETURN_IF_ERROR(c.u32(r.metadata_count, "metadata_count"));
  PIVOT_RETURN_IF_ERROR(c.u32(r.chunk_count, "chunk_count"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.message_start_time, "message_start_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.message_end_time, "message_end_time"));
  return c.u16_u64_map(r.channel_message_counts, "channel_message_counts");
}
Status parse(Cursor& c, Metadata& r) {
  PIVOT_RETURN_IF_ERROR(c.string(r.name, "name"));
  return c.string_map(r.metadata, "metadata");
}
Status parse(Cursor& c, MetadataIndex& r) {
  PIVOT_RETURN_IF_ERROR(c.u64(r.offset, "offset"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.length, "length"));
  return c.string(r.name, "name");
}
Status parse(Cursor& c, SummaryOffset& r) {
  PIVOT_RETURN_IF_ERROR(c.u8(r.group_opcode, "group_opcode"));
  PIVOT_RETURN_IF_ERROR(c.u64(r.group_start, "group_start"));
  return c.u64(r.group_length, "group_length");
}
Status parse(Cursor& c, DataEnd& r) { return c.u32(r.data_section_crc, "data_section_crc"); }

template <typename T>
Status parse_as(ByteView body, std::uint64_t body_offset, std::string_view name, Record& out) {
  Cursor c(body, body_offset, name);
  T value;
  PIVOT_RETURN_IF_ERROR(parse(c, value));
  out = std::move(value);
  return Status::ok();
}

}  // namespace

void encode_record(ByteBuffer& out, const Record& record) {
  const std::size_t at = begin_record(out, record_opcode(record));
  std::visit([&](const auto& r) { body(out, r); }, record);
  end_record(out, at);
}

void encode_message(ByteBuffer& out, const MessageView& m) {
  std::uint8_t* p = out.extend(message_record_size(m.data.size()));
  p[0] = static_cast<std::uint8_t>(Opcode::kMessage);
  ByteBuffer::store_le<std::uint64_t>(p + 1, 2 + 4 + 8 + 8 + m.data.size());
  ByteBuffer::store_le(p + 9, m.channel_id);
  ByteBuffer::store_le(p + 11, m.sequence);
  ByteBuffer::store_le(p + 15, m.log_time);
  ByteBuffer::store_le(p + 23, m.publish_time);
  if (!m.data.empty()) std::memcpy(p + 31, m.data.data(), m.data.size());
}

Status parse_record(std::uint8_t opcode, ByteView body, std::uint64_t offset, Record& out) {
  const std::uint64_t b = offset + kRecordPrefix;
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader:
      return parse_as<Header>(body, b, "Header", out);
    case Opcode::kFooter:
      return parse_as<Footer>(body, b, "Footer", out);
    case Opcode::kSchema:
      return parse_as<Schema>(body, b, "Schema", out);
    case Opcode::kChannel:
      return parse_as<Channel>(body, b, "Channel", out);
    case Opcode::kMessage:
      return parse_as<Message>(body, b, "Message", out);
    case Opcode::kChunk:
      return parse_as<Chunk>(body, b, "Chunk", out);
    case Opcode::kMessageIndex:
      return parse_as<MessageIndex>(body, b, "MessageIndex", out);
    case Opcode::kChunkIndex:
      return parse_as<ChunkIndex>(body, b, "ChunkIndex", out);
    case Opcode::kAttachment:
      return parse_as<Attachment>(body, b, "Attachment", out);
    case Opcode::kAttachmentIndex:
      return parse_as<AttachmentIndex>(body, b, "AttachmentIndex", out);
    case Opcode::kStatistics:
      return parse_as<Statistics>(body, b, "Statistics", out);
    case Opcode::kMetadata:
      return parse_as<Metadata>(body, b, "Metadata", out);
    case Opcode::kMetadataIndex:
      return parse_as<MetadataIndex>(body, b, "MetadataIndex", out);
    case Opcode::kSummaryOffset:
      return parse_as<SummaryOffset>(body, b, "SummaryOffset", out);
    case Opcode::kDataEnd:
      return parse_as<DataEnd>(body, b, "DataEnd", out);
  }
  out = UnknownRecord{opcode, Bytes(body.begin(), body.end())};
  return Status::ok();
}

// --- Cursor ---------------------------------------------------------------------------------

Status Cursor::fail(const char* field, const std::string& why) const {
  return Status::error(std::string(record_) + "." + field + " at byte " +
                       std::to_string(file_offset()) + ": " + why);
}

Status Cursor::fixed(void* out, std::size_t n, const char* field) {
  if (remaining() < n) {
    return fail(field, "record ends after " + std::to_string(remaining()) + " bytes, field needs " +
                           std::to_string(n));
  }
  std::memcpy(out, body_.data() + pos_, n);
  pos_ += n;
  return Status::ok();
}

Status Cursor::length_prefixed(std::uint64_t n, const char* field, ByteView& out) {
  if (n > remaining()) {
    return fail(field, "length " + std::to_string(n) + " runs past the end of the record (" +
                           std::to_string(remaining()) + " bytes left)");
  }
  out = body_.subspan(pos_, static_cast<std::size_t>(n));
  pos_ += static_cast<std::size_t>(n);
  return Status::ok();
}

Status Cursor::string(std::string& v, const char* field) {
  std::uint32_t n = 0;
  PIVOT_RETURN_IF_ERROR(u32(n, field));
  ByteView s;
  PIVOT_RETURN_IF_ERROR(length_prefixed(n, field, s));
  v.assign(reinterpret_cast<const char*>(s.data()), s.size());
  return Status::ok();
}

Status Cursor::bytes32(Bytes& v, const char* field) {
  std::uint32_t n = 0;
  PIVOT_RETURN_IF_ERROR(u32(n, field));
  ByteView s;
  PIVOT_RETURN_IF_ERROR(length_prefixed(n, field, s));
  v.assign(s.begin(), s.end());
  return Status::ok();
}

Status Cursor::bytes64(Bytes& v, const char* field) {
  std::uint64_t n = 0;
  PIVOT_RETURN_IF_ERROR(u64(n, field));
  ByteView s;
  PIVOT_RETURN_IF_ERROR(length_prefixed(n, field, s));
  v.assign(s.begin(), s.end());
  return Status::ok();
}

Status Cursor::string_map(KeyValueMap& v, const char* field) {
  std::uint32_t n = 0;
  PIVOT_RETURN_IF_ERROR(u32(n, field));
  ByteView s;
  PIVOT_RETURN_IF_ERROR(length_prefixed(n, field, s));
  Cursor inner(s, file_offset() - n, record_);
  while (inner.remaining() > 0) {
    std::string key, value;
    PIVOT_RETURN_IF_ERROR(inner.string(key, field));
    PIVOT_RETURN_IF_ERROR(inner.string(value, field));
    v[std::move(key)] = std::move(value);
  }
  return Status::ok();
}

Status Cursor::u16_u64_map(std::map<std::uint16_t, std::uint64_t>& v, const char* field) {
  std::uint32_t n = 0;
  PIVOT_RETURN_IF_ERROR(u32(n, field));
  if (n % 10 != 0) return fail(field, "length " + std::to_string(n) + " is not a multiple of 10");
  ByteView s;
  PIVOT_RETURN_IF_ERROR(length_prefixed(n, field, s));
  Cursor inner(s, file_offset() - n, record_);
  while (inner.remaining() > 0) {
    std::uint16_t key = 0;
    std::uint64_t value = 0;
    PIVOT_RETURN_IF_ERROR(inner.u16(key, field));
    PIVOT_RETURN_IF_ERROR(inner.u64(value, field));
    v[key] = value;
  }
  return Status::ok();
}

}  // namespace pivot::logs::internal
