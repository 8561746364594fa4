// The public MCAP reader conformance corpus: every file through the streamed reader, through the
// indexed reader (in log-time and in file order, attachments and metadata through their indexes)
// and through validate, compared with the corpus's expected JSON after parsing, so key order does
// not matter.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"

namespace pivot::logs {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json num(std::uint64_t v) { return std::to_string(v); }
json bytes(const Bytes& b) {
  json a = json::array();
  for (std::uint8_t x : b) a.push_back(std::to_string(x));
  return a;
}
json str_map(const KeyValueMap& m) {
  json o = json::object();
  for (const auto& [k, v] : m) o[k] = v;
  return o;
}
json u16_map(const std::map<std::uint16_t, std::uint64_t>& m) {
  json o = json::object();
  for (const auto& [k, v] : m) o[std::to_string(k)] = std::to_string(v);
  return o;
}

// Fields as [name, value] pairs sorted by name, the corpus's form.
json record(const char* type, std::map<std::string, json> fields) {
  json f = json::array();
  for (auto& [k, v] : fields) f.push_back(json::array({k, v}));
  return {{"type", type}, {"fields", f}};
}

json to_json(const Record& r) {
  struct V {
    json operator()(const Header& h) {
      return record("Header", {{"library", h.library}, {"profile", h.profile}});
    }
    json operator()(const Footer& f) {
      return record("Footer", {{"summary_crc", num(f.summary_crc)},
                               {"summary_offset_start", num(f.summary_offset_start)},
                               {"summary_start", num(f.summary_start)}});
    }
    json operator()(const Schema& s) {
      return record(
          "Schema",
          {{"data", bytes(s.data)}, {"encoding", s.encoding}, {"id", num(s.id)}, {"name", s.name}});
    }
    json operator()(const Channel& c) {
      return record("Channel", {{"id", num(c.id)},
                                {"message_encoding", c.message_encoding},
                                {"metadata", str_map(c.metadata)},
                                {"schema_id", num(c.schema_id)},
                                {"topic", c.topic}});
    }
    json operator()(const Message& m) {
      return record("Message", {{"channel_id", num(m.channel_id)},
                                {"data", bytes(m.data)},
                                {"log_time", num(m.log_time)},
                                {"publish_time", num(m.publish_time)},
                                {"sequence", num(m.sequence)}});
    }
    json operator()(const Chunk&) { return record("Chunk", {}); }
    json operator()(const MessageIndex&) { return record("MessageIndex", {}); }
    json operator()(const ChunkIndex& c) {
      return record("ChunkIndex", {{"chunk_length", num(c.chunk_length)},
                                   {"chunk_start_offset", num(c.chunk_start_offset)},
                                   {"compressed_size", num(c.compressed_size)},
                                   {"compression", c.compression},
                                   {"message_end_time", num(c.message_end_time)},
                                   {"message_index_length", num(c.message_index_length)},
                                   {"message_index_offsets", u16_map(c.message_index_offsets)},
                                   {"message_start_time", num(c.message_start_time)},
                                   {"uncompressed_size", num(c.uncompressed_size)}});
    }
    json operator()(const Attachment& a) {
      return record("Attachment", {{"create_time", num(a.create_time)},
                                   {"data", bytes(a.data)},
                                   {"log_time", num(a.log_time)},
                                   {"media_type", a.media_type},
                                   {"name", a.name}});
    }
    json operator()(const AttachmentIndex& a) {
      return record("AttachmentIndex", {{"create_time", num(a.create_time)},
                                        {"data_size", num(a.data_size)},
                                        {"length", num(a.length)},
                                        {"log_time", num(a.log_time)},
                                        {"media_type", a.media_type},
                                        {"name", a.name},
                                        {"offset", num(a.offset)}});
    }
    json operator()(const Statistics& s) {
      return record("Statistics", {{"attachment_count", num(s.attachment_count)},
                                   {"channel_count", num(s.channel_count)},
                                   {"channel_message_counts", u16_map(s.channel_message_counts)},
                                   {"chunk_count", num(s.chunk_count)},
                                   {"message_count", num(s.message_count)},
                                   {"message_end_time", num(s.message_end_time)},
                                   {"message_start_time", num(s.message_start_time)},
                                   {"metadata_count", num(s.metadata_count)},
                                   {"schema_count", num(s.schema_count)}});
    }
    json operator()(const Metadata& m) {
      return record("Metadata", {{"metadata", str_map(m.metadata)}, {"name", m.name}});
    }
    json operator()(const MetadataIndex& m) {
      return record("MetadataIndex",
                    {{"length", num(m.length)}, {"name", m.name}, {"offset", num(m.offset)}});
    }
    json operator()(const SummaryOffset& s) {
      return record("SummaryOffset", {{"group_length", num(s.group_length)},
                                      {"group_opcode", num(s.group_opcode)},
                                      {"group_start", num(s.group_start)}});
    }
    json operator()(const DataEnd& d) {
      return record("DataEnd", {{"data_section_crc", num(d.data_section_crc)}});
    }
    json operator()(const UnknownRecord& u) {
      return record("Unknown", {{"opcode", num(u.opcode)}});
    }
  };
  return std::visit(V{}, r);
}

Status streamed(const fs::path& file, json& out) {
  FileSource src;
  PIVOT_RETURN_IF_ERROR(src.open(file.string()));
  McapStreamReader reader(src);
  json records = json::array();
  Record r;
  bool done = false;
  while (true) {
    PIVOT_RETURN_IF_ERROR(reader.next(r, done));
    if (done) break;
    if (!std::holds_alternative<MessageIndex>(r)) records.push_back(to_json(r));
  }
  out = {{"records", records}};
  return Status::ok();
}

Status indexed(const fs::path& file, json& out, MessageOrder order = MessageOrder::kLogTime) {
  McapReader reader;
  PIVOT_RETURN_IF_ERROR(reader.open(file.string()));
  json schemas = json::array(), channels = json::array(), messages = json::array(),
       stats = json::array();
  for (const auto& [id, s] : reader.schemas()) schemas.push_back(to_json(s));
  for (const auto& [id, c] : reader.channels()) channels.push_back(to_json(c));
  ReadMessagesOptions options;
  options.order = order;
  PIVOT_RETURN_IF_ERROR(reader.read_messages(options, [&](const MessageEvent& e) {
    const MessageView& m = e.message;
    messages.push_back(to_json(Message{m.channel_id, m.sequence, m.log_time, m.publish_time,
                                       Bytes(m.data.begin(), m.data.end())}));
    return true;
  }));
  if (reader.statistics()) stats.push_back(to_json(*reader.statistics()));
  out = {
      {"schemas", schemas}, {"channels", channels}, {"messages", messages}, {"statistics", stats}};
  // Attachments and metadata through their indexes, where the file has them.
  json attachments = json::array(), metadata = json::array();
  for (const AttachmentIndex& ai : reader.attachment_indexes()) {
    Attachment a;
    PIVOT_RETURN_IF_ERROR(reader.read_attachment(ai, a));
    attachments.push_back(to_json(a));
  }
  for (const MetadataIndex& mi : reader.metadata_indexes()) {
    Metadata m;
    PIVOT_RETURN_IF_ERROR(reader.read_metadata(mi, m));
    metadata.push_back(to_json(m));
  }
  if (!attachments.empty()) out["attachments"] = attachments;
  if (!metadata.empty()) out["metadata"] = metadata;
  return Status::ok();
}

bool has_feature(const json& expected, const char* feature) {
  const auto& f = expected["meta"]["variant"]["features"];
  return std::find(f.begin(), f.end(), feature) != f.end();
}

// The indexed expectation, derived from the streamed one as the corpus README describes (messages
// in log-time order, or as the file holds them), with the attachments and metadata the file
// indexes.
json expected_indexed(const json& streamed, MessageOrder order = MessageOrder::kLogTime) {
  std::map<std::uint64_t, json> schemas, channels;
  json messages = json::array(), stats = json::array();
  auto id_of = [](const json& rec) {
    for (const auto& f : rec["fields"])
      if (f[0] == "id") return std::stoull(f[1].get<std::string>());
    return 0ull;
  };
  auto log_time = [](const json& rec) {
    for (const auto& f : rec["fields"])
      if (f[0] == "log_time") return std::stoull(f[1].get<std::string>());
    return 0ull;
  };
  json attachments = json::array(), metadata = json::array();
  for (const auto& rec : streamed["records"]) {
    if (rec["type"] == "Schema") schemas[id_of(rec)] = rec;
    if (rec["type"] == "Channel") channels[id_of(rec)] = rec;
    if (rec["type"] == "Message") messages.push_back(rec);
    if (rec["type"] == "Statistics") stats.push_back(rec);
    if (rec["type"] == "Attachment") attachments.push_back(rec);
    if (rec["type"] == "Metadata") metadata.push_back(rec);
  }
  if (order == MessageOrder::kLogTime) {
    std::stable_sort(messages.begin(), messages.end(),
                     [&](const json& a, const json& b) { return log_time(a) < log_time(b); });
  }
  json s = json::array(), c = json::array();
  for (auto& [k, v] : schemas) s.push_back(v);
  for (auto& [k, v] : channels) c.push_back(v);
  json out{{"schemas", s}, {"channels", c}, {"messages", messages}, {"statistics", stats}};
  // The corpus's attachments carry no CRC field; ours are compared on the corpus's fields.
  if (has_feature(streamed, "ax") && !attachments.empty()) out["attachments"] = attachments;
  if (has_feature(streamed, "mdx") && !metadata.empty()) out["metadata"] = metadata;
  return out;
}

TEST(Conformance, EveryFileThroughEveryReaderAndValidate) {
  const fs::path dir = fs::path(PIVOT_SHARED_DIR) / "conformance" / "mcap";
  if (!fs::exists(dir))
    GTEST_SKIP() << "conformance corpus not found at " << dir << " (a user's clone)";
  int cases = 0, with_messages = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.path().extension() != ".mcap") continue;
    SCOPED_TRACE(entry.path().filename().string());
    fs::path expect_path = entry.path();
    expect_path.replace_extension(".json");
    const json expected = json::parse(std::ifstream(expect_path));
    json got;
    const Status s = streamed(entry.path(), got);
    ASSERT_TRUE(s.is_ok()) << s.message();
    EXPECT_EQ(got["records"], expected["records"]) << "streamed: " << got.dump();
    for (MessageOrder order : {MessageOrder::kLogTime, MessageOrder::kFile}) {
      const Status i = indexed(entry.path(), got, order);
      ASSERT_TRUE(i.is_ok()) << i.message();
      EXPECT_EQ(got, expected_indexed(expected, order))
          << (order == MessageOrder::kFile ? "indexed, file order: " : "indexed: ") << got.dump();
    }
    const Status v = validate_mcap(entry.path().string());
    EXPECT_TRUE(v.is_ok()) << "validate: " << v.message();
    ++cases;
    with_messages += !got["messages"].empty();
  }
  EXPECT_EQ(cases, 416);
  EXPECT_GT(with_messages, 0);
  std::printf("conformance: %d files through every reader and validate (%d with messages)\n", cases,
              with_messages);
}

}  // namespace
}  // namespace pivot::logs
