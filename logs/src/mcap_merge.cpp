// `merge_mcap` (mcap_tools.hpp): many complete logs into one indexed log; `expand_mcap_paths`.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/mcap_writer.hpp"

namespace pivot::logs {

namespace {

// What makes two channels the same channel: everything but their ids, with the schema's content.
using ChannelKey =
    std::tuple<std::string, std::string, KeyValueMap, std::string, std::string, Bytes>;

ChannelKey key_of(const Channel& c, const Schema* s) {
  return {c.topic,          c.message_encoding,   c.metadata,
          s ? s->name : "", s ? s->encoding : "", s ? s->data : Bytes{}};
}

// The merge's state across inputs.
struct Merger {
  McapWriter& writer;
  MergeReport& report;
  std::map<ChannelKey, std::uint16_t> channels;     // → output channel id
  std::map<std::string, std::string> topic_owner;   // topic → the input that made its channel
  std::map<std::uint16_t, std::uint32_t> sequence;  // output channel → next sequence number
  std::set<std::pair<std::string, KeyValueMap>> metadata;

  // Output channel ids of one input's channels, registering new ones.
  Status map_channels(const std::string& path, const McapReader& reader,
                      std::map<std::uint16_t, std::uint16_t>& ids) {
    for (const auto& [id, c] : reader.channels()) {
      const auto s = reader.schemas().find(c.schema_id);
      const Schema* schema = s == reader.schemas().end() ? nullptr : &s->second;
      const ChannelKey key = key_of(c, schema);
      if (const auto it = channels.find(key); it != channels.end()) {
        ids[id] = it->second;
        continue;
      }
      if (const auto owner = topic_owner.find(c.topic); owner != topic_owner.end())
        return Status::error(path + ": channel " + c.topic + " differs from the one in " +
                             owner->second + " (schema, encoding or metadata)");
      std::uint16_t schema_id = 0;
      if (schema) {
        // The writer returns the id of an identical schema it already has; ids count from 1.
        PIVOT_RETURN_IF_ERROR(
            writer.add_schema(schema->name, schema->encoding, schema->data, schema_id));
        report.schemas = std::max<std::uint64_t>(report.schemas, schema_id);
      }
      std::uint16_t out = 0;
      PIVOT_RETURN_IF_ERROR(
          writer.add_channel(schema_id, c.topic, c.message_encoding, c.metadata, out));
      channels.emplace(key, out);
      topic_owner.emplace(c.topic, path);
      ids[id] = out;
      ++report.channels;
    }
    return Status::ok();
  }

  Status add(const std::string& path) {
    McapReader reader;
    PIVOT_RETURN_IF_ERROR(reader.open(path).with_context(path));
    std::map<std::uint16_t, std::uint16_t> ids;
    PIVOT_RETURN_IF_ERROR(map_channels(path, reader, ids));
    Status failure;
    const auto copy = [&](const MessageEvent& e) {
      MessageView m = e.message;
      m.channel_id = ids.at(e.channel.id);
      m.sequence = sequence[m.channel_id]++;
      failure = writer.write(m);
      ++report.messages;
      return failure.is_ok();
    };
    PIVOT_RETURN_IF_ERROR(reader.read_messages({}, copy).with_context(path));
    PIVOT_RETURN_IF_ERROR(failure);
    for (const AttachmentIndex& index : reader.attachment_indexes()) {
      Attachment a;
      PIVOT_RETURN_IF_ERROR(reader.read_attachment(index, a).with_context(path));
      PIVOT_RETURN_IF_ERROR(writer.write_attachment(a));
      ++report.attachments;
    }
    for (const MetadataIndex& index : reader.metadata_indexes()) {
      Metadata m;
      PIVOT_RETURN_IF_ERROR(reader.read_metadata(index, m).with_context(path));
      if (!metadata.emplace(m.name, m.metadata).second) continue;
      PIVOT_RETURN_IF_ERROR(writer.write_metadata(m));
      ++report.metadata;
    }
    ++report.inputs;
    return Status::ok();
  }
};

}  // namespace

Status expand_mcap_paths(const std::vector<std::string>& paths, std::vector<std::string>& files) {
  files.clear();
  for (const std::string& p : paths) {
    std::error_code ec;
    if (std::filesystem::is_directory(p, ec)) {
      std::vector<std::string> inside;
      for (const auto& e : std::filesystem::directory_iterator(p, ec))
        if (e.is_regular_file() && e.path().extension() == ".mcap") inside.push_back(e.path());
      if (inside.empty()) return Status::error(p + ": no .mcap files in this folder");
      std::sort(inside.begin(), inside.end());
      files.insert(files.end(), inside.begin(), inside.end());
    } else if (std::filesystem::exists(p, ec)) {
      files.push_back(p);
    } else {
      return Status::error(p + ": no such file or folder");
    }
  }
  return Status::ok();
}

Status merge_mcap(const std::vector<std::string>& inputs, const std::string& out,
                  MergeReport& report, const WriterOptions& options) {
  report = MergeReport{};
  if (inputs.empty()) return Status::error("merge: no input logs");
  std::error_code ec;
  for (const std::string& in : inputs) {
    if (in == out || (std::filesystem::exists(out, ec) && std::filesystem::equivalent(in, out, ec)))
      return Status::error("merge: the output " + out + " is also an input");
  }
  const std::string tmp = out + ".tmp";
  McapWriter writer;
  PIVOT_RETURN_IF_ERROR(writer.open(tmp, options));
  Merger merger{writer, report, {}, {}, {}, {}};
  for (const std::string& in : inputs) {
    if (const Status s = merger.add(in); !s.is_ok()) {
      (void)writer.close();
      std::remove(tmp.c_str());
      return s.with_context("merge");
    }
  }
  PIVOT_RETURN_IF_ERROR(writer.close());
  if (std::rename(tmp.c_str(), out.c_str()) != 0)
    return Status::error("merge: cannot rename " + tmp + " to " + out);
  return Status::ok();
}

}  // namespace pivot::logs
