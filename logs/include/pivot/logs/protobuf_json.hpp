// Decoding logged protobuf messages without their C++ types: the schema's FileDescriptorSet is
// loaded into a descriptor pool and each message printed as one line of JSON.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "pivot/logs/mcap_records.hpp"
#include "pivot/logs/status.hpp"

namespace google::protobuf {
class Message;
}  // namespace google::protobuf

namespace pivot::logs {

// Caches one descriptor pool per schema. Not copyable (owns pools and factories).
class ProtobufDecoder {
 public:
  ProtobufDecoder();
  ~ProtobufDecoder();
  ProtobufDecoder(const ProtobufDecoder&) = delete;
  ProtobufDecoder& operator=(const ProtobufDecoder&) = delete;

  // `json` receives the message in protobuf's JSON mapping with the .proto field names, one line.
  // A schema that is not protobuf, a descriptor set that does not load, or bytes that do not parse
  // as the named type give an error saying which.
  Status to_json(const Schema& schema, ByteView data, std::string& json);
  // `message` receives the bytes parsed as the schema's type (a dynamic message of the schema's
  // own descriptor pool, valid while this decoder lives). Errors: as to_json.
  Status parse(const Schema& schema, ByteView data,
               std::unique_ptr<google::protobuf::Message>& message);

 private:
  struct Entry;
  std::map<std::uint16_t, std::unique_ptr<Entry>> entries_;
};

// A canonical JSON form of a message, shared with the independent reader in tests/node: .proto
// field names, fields in number order, unset proto3 scalars omitted, 64-bit integers as strings,
// enums as numbers, bytes as base64, floating point printed to round-trip exactly.
[[nodiscard]] std::string canonical_json(const google::protobuf::Message& message);

}  // namespace pivot::logs
