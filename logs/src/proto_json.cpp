#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/message.h>
#include <google/protobuf/stubs/logging.h>
#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "pivot/logs/protobuf_json.hpp"

namespace pivot::logs {

namespace pb = google::protobuf;

struct ProtobufDecoder::Entry {
  pb::DescriptorPool pool;
  std::unique_ptr<pb::DynamicMessageFactory> factory;
  const pb::Message* prototype = nullptr;
  std::string error;  // set when the schema could not be loaded
};

ProtobufDecoder::ProtobufDecoder() = default;
ProtobufDecoder::~ProtobufDecoder() = default;

namespace {

// libprotobuf reports some problems (invalid UTF-8, descriptor errors) on stderr through its log;
// while one of these is alive they are collected here instead, to go into pivot's one-line error.
// The handler is installed once (SetLogHandler is not thread-safe) and passes on what is logged
// outside a capture to the handler it replaced.
thread_local std::string* captured_log = nullptr;
pb::LogHandler* previous_handler = nullptr;

void capture(pb::LogLevel level, const char* file, int line, const std::string& text) {
  if (!captured_log) {
    if (previous_handler) previous_handler(level, file, line, text);
    return;
  }
  if (!captured_log->empty()) *captured_log += "; ";
  for (char c : text) *captured_log += (c == '\n' || c == '\r') ? ' ' : c;
}

class CapturedProtobufLog {
 public:
  CapturedProtobufLog() {
    static const bool installed = [] {
      previous_handler = pb::SetLogHandler(&capture);
      return true;
    }();
    (void)installed;
    captured_log = &text_;
  }
  ~CapturedProtobufLog() { captured_log = nullptr; }
  CapturedProtobufLog(const CapturedProtobufLog&) = delete;
  CapturedProtobufLog& operator=(const CapturedProtobufLog&) = delete;
  // " (libprotobuf: ...)" when something was logged.
  [[nodiscard]] std::string suffix() const {
    return text_.empty() ? "" : " (libprotobuf: " + text_ + ")";
  }

 private:
  std::string text_;
};

// Collects a descriptor's build errors into one line.
class ErrorLine final : public pb::DescriptorPool::ErrorCollector {
 public:
  void AddError(const std::string& file, const std::string& element, const pb::Message*,
                ErrorLocation, const std::string& message) override {
    if (!text.empty()) text += "; ";
    text += file + (element.empty() ? "" : " " + element) + ": " + message;
  }
  std::string text;
};

// Loads the descriptor set into the entry's pool and finds the schema's type.
void load(const Schema& schema, ProtobufDecoder& /*unused*/, auto& e) {
  CapturedProtobufLog log;
  pb::FileDescriptorSet set;
  if (schema.data.size() > static_cast<std::size_t>(INT32_MAX) ||
      !set.ParseFromArray(schema.data.data(), static_cast<int>(schema.data.size()))) {
    e.error =
        "schema " + std::to_string(schema.id) + " (" + schema.name + ") is not a FileDescriptorSet";
    return;
  }
  for (const pb::FileDescriptorProto& file : set.file()) {
    ErrorLine errors;
    if (!e.pool.BuildFileCollectingErrors(file, &errors)) {
      e.error = "schema " + schema.name + ": file " + file.name() + " does not load" +
                (errors.text.empty() ? "" : ": " + errors.text) + log.suffix();
      return;
    }
  }
  const pb::Descriptor* d = e.pool.FindMessageTypeByName(schema.name);
  if (!d) {
    e.error = "schema " + schema.name + ": its descriptor set has no message of that name";
    return;
  }
  e.factory = std::make_unique<pb::DynamicMessageFactory>(&e.pool);
  e.prototype = e.factory->GetPrototype(d);
}

}  // namespace

Status ProtobufDecoder::parse(const Schema& schema, ByteView data,
                              std::unique_ptr<pb::Message>& message) {
  if (schema.encoding != "protobuf") {
    return Status::error("schema " + schema.name + " has encoding \"" + schema.encoding +
                         "\", not protobuf");
  }
  auto& slot = entries_[schema.id];
  if (!slot) {
    slot = std::make_unique<Entry>();
    load(schema, *this, *slot);
  }
  if (!slot->error.empty()) return Status::error(slot->error);
  CapturedProtobufLog log;
  message.reset(slot->prototype->New());
  if (data.size() > static_cast<std::size_t>(INT32_MAX) ||
      !message->ParseFromArray(data.data(), static_cast<int>(data.size()))) {
    return Status::error("message bytes do not parse as " + schema.name + log.suffix());
  }
  return Status::ok();
}

Status ProtobufDecoder::to_json(const Schema& schema, ByteView data, std::string& json) {
  std::unique_ptr<pb::Message> message;
  PIVOT_RETURN_IF_ERROR(parse(schema, data, message));
  CapturedProtobufLog log;
  pb::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  json.clear();
  const auto status = pb::util::MessageToJsonString(*message, &json, options);
  if (!status.ok()) {
    return Status::error("cannot print " + schema.name + " as JSON: " + status.ToString() +
                         log.suffix());
  }
  return Status::ok();
}

// --- canonical JSON ---------------------------------------------------------------------------

namespace {

void append_escaped(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  out += '"';
}

void append_double(std::string& out, double v) {
  if (std::isnan(v)) return out.append("\"NaN\""), void();
  if (std::isinf(v)) return out.append(v > 0 ? "\"Infinity\"" : "\"-Infinity\""), void();
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  out += buf;
}

void append_base64(std::string& out, const std::string& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  out += '"';
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[v >> 18], out += kAlphabet[(v >> 12) & 63], out += kAlphabet[(v >> 6) & 63],
        out += kAlphabet[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += kAlphabet[v >> 18], out += kAlphabet[(v >> 12) & 63], out += "==";
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += kAlphabet[v >> 18], out += kAlphabet[(v >> 12) & 63], out += kAlphabet[(v >> 6) & 63],
        out += '=';
  }
  out += '"';
}

void append_message(std::string& out, const pb::Message& m);

// One value of a field: element `index` of a repeated field, or the singular value (index < 0).
void append_value(std::string& out, const pb::Message& m, const pb::FieldDescriptor& f, int index) {
  const pb::Reflection& r = *m.GetReflection();
  const bool rep = index >= 0;
  using T = pb::FieldDescriptor;
  switch (f.cpp_type()) {
    case T::CPPTYPE_INT32:
      out += std::to_string(rep ? r.GetRepeatedInt32(m, &f, index) : r.GetInt32(m, &f));
      break;
    case T::CPPTYPE_UINT32:
      out += std::to_string(rep ? r.GetRepeatedUInt32(m, &f, index) : r.GetUInt32(m, &f));
      break;
    case T::CPPTYPE_INT64:
      out += '"' + std::to_string(rep ? r.GetRepeatedInt64(m, &f, index) : r.GetInt64(m, &f)) + '"';
      break;
    case T::CPPTYPE_UINT64:
      out +=
          '"' + std::to_string(rep ? r.GetRepeatedUInt64(m, &f, index) : r.GetUInt64(m, &f)) + '"';
      break;
    case T::CPPTYPE_DOUBLE:
      append_double(out, rep ? r.GetRepeatedDouble(m, &f, index) : r.GetDouble(m, &f));
      break;
    case T::CPPTYPE_FLOAT:
      append_double(out, rep ? r.GetRepeatedFloat(m, &f, index) : r.GetFloat(m, &f));
      break;
    case T::CPPTYPE_BOOL:
      out += (rep ? r.GetRepeatedBool(m, &f, index) : r.GetBool(m, &f)) ? "true" : "false";
      break;
    case T::CPPTYPE_ENUM:
      out += std::to_string(rep ? r.GetRepeatedEnumValue(m, &f, index) : r.GetEnumValue(m, &f));
      break;
    case T::CPPTYPE_STRING: {
      const std::string s = rep ? r.GetRepeatedString(m, &f, index) : r.GetString(m, &f);
      if (f.type() == T::TYPE_BYTES)
        append_base64(out, s);
      else
        append_escaped(out, s);
      break;
    }
    case T::CPPTYPE_MESSAGE:
      append_message(out, rep ? r.GetRepeatedMessage(m, &f, index) : r.GetMessage(m, &f));
      break;
  }
}

void append_message(std::string& out, const pb::Message& m) {
  std::vector<const pb::FieldDescriptor*> fields;
  m.GetReflection()->ListFields(m, &fields);  // set fields, by number
  out += '{';
  bool first = true;
  for (const pb::FieldDescriptor* f : fields) {
    if (!first) out += ',';
    first = false;
    append_escaped(out, f->name());
    out += ':';
    if (!f->is_repeated()) {
      append_value(out, m, *f, -1);
      continue;
    }
    out += '[';
    const int n = m.GetReflection()->FieldSize(m, f);
    for (int i = 0; i < n; ++i) {
      if (i) out += ',';
      append_value(out, m, *f, i);
    }
    out += ']';
  }
  out += '}';
}

}  // namespace

std::string canonical_json(const pb::Message& message) {
  std::string out;
  append_message(out, message);
  return out;
}

}  // namespace pivot::logs
