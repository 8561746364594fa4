// Encoding and bounds-checked parsing of MCAP record bodies.
#pragma once

#include <cstdint>

#include "byte_buffer.hpp"
#include "pivot/logs/mcap_records.hpp"
#include "pivot/logs/status.hpp"

namespace pivot::logs::internal {

// Size of a record's opcode and length prefix.
inline constexpr std::size_t kRecordPrefix = 9;

// Appends the whole record (opcode, length, body) to `out`.
void encode_record(ByteBuffer& out, const Record& record);
void encode_message(ByteBuffer& out, const MessageView& message);
// Message record size for a payload of `data_size` bytes.
[[nodiscard]] inline std::uint64_t message_record_size(std::size_t data_size) {
  return kRecordPrefix + 2 + 4 + 8 + 8 + data_size;
}

// Bytes of an Attachment body that its CRC covers (every field before `crc`; padding excluded).
[[nodiscard]] inline std::size_t attachment_crc_size(const Attachment& a) {
  return 8 + 8 + 4 + a.name.size() + 4 + a.media_type.size() + 8 + a.data.size();
}

// The opcode a record is written with.
[[nodiscard]] Opcode record_opcode(const Record& record);

// Parses a record body of `opcode`. `offset` is where the record starts in the file (for messages).
// Unknown trailing fields are ignored; unknown opcodes give UnknownRecord.
Status parse_record(std::uint8_t opcode, ByteView body, std::uint64_t offset, Record& out);

// Bounds-checked reader over a record body; every failure names the field and the file offset.
class Cursor {
 public:
  Cursor(ByteView body, std::uint64_t body_offset, std::string_view record)
      : body_(body), base_(body_offset), record_(record) {}

  Status u8(std::uint8_t& v, const char* field) { return fixed(&v, sizeof v, field); }
  Status u16(std::uint16_t& v, const char* field) { return fixed(&v, sizeof v, field); }
  Status u32(std::uint32_t& v, const char* field) { return fixed(&v, sizeof v, field); }
  Status u64(std::uint64_t& v, const char* field) { return fixed(&v, sizeof v, field); }
  Status string(std::string& v, const char* field);
  Status bytes32(Bytes& v, const char* field);
  Status bytes64(Bytes& v, const char* field);
  Status string_map(KeyValueMap& v, const char* field);
  Status u16_u64_map(std::map<std::uint16_t, std::uint64_t>& v, const char* field);
  Status rest(Bytes& v) {
    v.assign(body_.begin() + static_cast<std::ptrdiff_t>(pos_), body_.end());
    pos_ = body_.size();
    return Status::ok();
  }
  [[nodiscard]] std::size_t remaining() const { return body_.size() - pos_; }
  [[nodiscard]] std::uint64_t file_offset() const { return base_ + pos_; }
  Status fail(const char* field, const std::string& why) const;

 private:
  Status fixed(void* out, std::size_t n, const char* field);
  Status length_prefixed(std::uint64_t n, const char* field, ByteView& out);

  ByteView body_;
  std::uint64_t base_;
  std::string_view record_;
  std::size_t pos_ = 0;
};

}  // namespace pivot::logs::internal
