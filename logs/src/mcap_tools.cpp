#include "pivot/logs/mcap_tools.hpp"

#include <algorithm>
#include <cstring>
#include <set>
#include <tuple>

#include "byte_buffer.hpp"
#include "mcap_chunk.hpp"
#include "mcap_codec.hpp"
#include "pivot/logs/crc32.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_writer.hpp"

namespace pivot::logs {

using internal::ByteBuffer;
using internal::kRecordPrefix;

namespace {

std::string at(std::uint64_t offset) { return " at byte " + std::to_string(offset); }

}  // namespace

// --- summarize --------------------------------------------------------------------------------

Status summarize_mcap(const std::string& path, FileSummary& out) {
  FileSource src;
  PIVOT_RETURN_IF_ERROR(src.open(path));
  McapReader reader;
  PIVOT_RETURN_IF_ERROR(reader.open(src));
  out = FileSummary{};
  out.header = reader.header();
  out.file_size = src.size();
  out.indexed = reader.has_summary();
  std::map<std::uint16_t, std::uint64_t> counts;
  if (reader.statistics() && reader.has_summary()) {
    const Statistics& st = *reader.statistics();
    out.message_count = st.message_count;
    out.message_start_time = st.message_start_time;
    out.message_end_time = st.message_end_time;
    counts = st.channel_message_counts;
    out.attachment_count = st.attachment_count;
    out.metadata_count = st.metadata_count;
  } else {
    // No statistics: count by reading every message, one chunk at a time.
    bool first = true;
    ReadMessagesOptions in_file_order;
    in_file_order.order = MessageOrder::kFile;
    PIVOT_RETURN_IF_ERROR(reader.read_messages(in_file_order, [&](const MessageEvent& e) {
      ++counts[e.channel.id];
      ++out.message_count;
      out.message_start_time =
          first ? e.message.log_time : std::min(out.message_start_time, e.message.log_time);
      out.message_end_time = std::max(out.message_end_time, e.message.log_time);
      first = false;
      return true;
    }));
    out.attachment_count = reader.attachment_indexes().size();
    out.metadata_count = reader.metadata_indexes().size();
  }
  for (const auto& [id, ch] : reader.channels()) {
    ChannelSummary cs{ch, "", "", counts.count(id) ? counts.at(id) : 0};
    if (const auto s = reader.schemas().find(ch.schema_id); s != reader.schemas().end()) {
      cs.schema_name = s->second.name;
      cs.schema_encoding = s->second.encoding;
    }
    out.channels.push_back(std::move(cs));
  }
  for (const ChunkIndex& ci : reader.chunk_indexes()) {
    CompressionSummary& c = out.compression[ci.compression];
    ++c.chunks;
    c.compressed_bytes += ci.compressed_size;
    c.uncompressed_bytes += ci.uncompressed_size;
  }
  return Status::ok();
}

// --- validate ---------------------------------------------------------------------------------

namespace {

// A chunk as the data section holds it, with the message index records that follow it.
struct ObservedChunk {
  ChunkIndex index;                  // as a writer would have written it
  std::set<std::uint16_t> channels;  // that have messages in it
  std::uint64_t message_index_bytes = 0;
};

// A MessageIndex record of the data section, checked against the chunk it follows.
struct ObservedMessageIndex {
  std::uint16_t channel_id = 0;
  std::uint64_t chunk_offset = UINT64_MAX;  // the chunk it follows; UINT64_MAX: none
  std::string problem;                      // empty when it lists exactly its chunk's messages
};

// What the file really holds, gathered in one streamed pass with one chunk in memory at a time.
// Memory grows with the number of records outside chunks, never with the messages inside them.
struct Observed {
  std::map<std::uint64_t, ObservedChunk> chunks;                  // by file offset
  std::map<std::uint64_t, ObservedMessageIndex> message_indexes;  // by file offset
  std::vector<AttachmentIndex> attachments;
  std::vector<MetadataIndex> metadata;
  Statistics stats;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::map<std::uint64_t, std::pair<Opcode, std::uint64_t>>
      summary_records;  // offset: opcode, size
  std::vector<SummaryOffset> summary_offsets;
  // The messages of the last chunk, per channel, while its message indexes follow it.
  std::uint64_t last_chunk = UINT64_MAX;
  std::map<std::uint16_t, std::vector<MessageIndexEntry>> last_chunk_messages;
  ByteBuffer scratch;  // the decompressed chunk, reused
  ReaderOptions options;
  bool in_summary = false;
};

void count_message(Statistics& st, std::uint64_t log_time, std::uint16_t channel_id) {
  st.message_start_time = st.message_count ? std::min(st.message_start_time, log_time) : log_time;
  st.message_end_time = std::max(st.message_end_time, log_time);
  ++st.message_count;
  ++st.channel_message_counts[channel_id];
}

// Schemas and channels, wherever they appear, must agree with any earlier one of the same id.
Status count_definition(Observed& o, const Record& r, std::uint64_t offset) {
  if (const auto* s = std::get_if<Schema>(&r)) {
    if (s->id == 0) return Status::error("Schema" + at(offset) + " has the reserved id 0");
    const auto [it, fresh] = o.schemas.emplace(s->id, *s);
    if (!fresh && !(it->second == *s))
      return Status::error("duplicate schema id " + std::to_string(s->id) + at(offset) +
                           " differs from the earlier one");
  }
  if (const auto* c = std::get_if<Channel>(&r)) {
    const auto [it, fresh] = o.channels.emplace(c->id, *c);
    if (!fresh && !(it->second == *c))
      return Status::error("duplicate channel id " + std::to_string(c->id) + at(offset) +
                           " differs from the earlier one");
  }
  return Status::ok();
}

// Opens a chunk (size cap, CRC), walks its records with every length checked and records, per
// channel, where each message sits.
Status observe_chunk(const Chunk& c, std::uint64_t offset, std::uint64_t length, Observed& o) {
  ByteView records;
  PIVOT_RETURN_IF_ERROR(
      internal::open_chunk(internal::chunk_view(c), offset, o.options, o.scratch, records));
  ObservedChunk oc{{c.message_start_time,
                    c.message_end_time,
                    offset,
                    length,
                    {},
                    0,
                    c.compression,
                    c.records.size(),
                    c.uncompressed_size},
                   {},
                   0};
  o.last_chunk = offset;
  o.last_chunk_messages.clear();
  internal::ChunkWalker walker(records, offset);
  std::uint64_t first = UINT64_MAX, last = 0;
  while (true) {
    std::uint8_t op = 0;
    ByteView body;
    std::uint64_t pos = 0;
    bool done = false;
    PIVOT_RETURN_IF_ERROR(walker.next(op, body, pos, done));
    if (done) break;
    if (op == static_cast<std::uint8_t>(Opcode::kMessage)) {
      MessageView m;
      PIVOT_RETURN_IF_ERROR(internal::parse_message_view(body, offset, m));
      if (!o.channels.count(m.channel_id)) {
        return Status::error("message at offset " + std::to_string(pos) + " of chunk" + at(offset) +
                             " is on channel " + std::to_string(m.channel_id) +
                             ", which no earlier Channel record defines");
      }
      o.last_chunk_messages[m.channel_id].push_back({m.log_time, pos});
      oc.channels.insert(m.channel_id);
      count_message(o.stats, m.log_time, m.channel_id);
      first = std::min(first, m.log_time);
      last = std::max(last, m.log_time);
      continue;
    }
    Record r;
    PIVOT_RETURN_IF_ERROR(internal::parse_record(op, body, offset, r)
                              .with_context("in chunk at byte " + std::to_string(offset)));
    PIVOT_RETURN_IF_ERROR(count_definition(o, r, offset));
  }
  if (first != UINT64_MAX && (first != c.message_start_time || last != c.message_end_time)) {
    return Status::error("chunk" + at(offset) + " says its messages span [" +
                         std::to_string(c.message_start_time) + ", " +
                         std::to_string(c.message_end_time) + "] but they span [" +
                         std::to_string(first) + ", " + std::to_string(last) + "]");
  }
  o.chunks.emplace(offset, std::move(oc));
  ++o.stats.chunk_count;
  return Status::ok();
}

// A message index right after its chunk is checked against that chunk's messages at once.
void observe_message_index(const MessageIndex& mi, std::uint64_t offset, std::uint64_t size,
                           Observed& o) {
  ObservedMessageIndex& om = o.message_indexes[offset];
  om.channel_id = mi.channel_id;
  if (o.last_chunk == UINT64_MAX) {
    om.problem = "message index" + at(offset) + " does not follow a chunk";
    return;
  }
  om.chunk_offset = o.last_chunk;
  o.chunks.at(o.last_chunk).message_index_bytes += size;
  const auto t = o.last_chunk_messages.find(mi.channel_id);
  const std::size_t n = t == o.last_chunk_messages.end() ? 0 : t->second.size();
  if (mi.records.size() != n) {
    om.problem = "summary disagrees with the data: entries of message index" + at(offset) + " is " +
                 std::to_string(mi.records.size()) + " in the index but " + std::to_string(n) +
                 " in the chunk";
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto& e = mi.records[i];
    if (e.offset != t->second[i].offset || e.log_time != t->second[i].log_time) {
      om.problem = "message index" + at(offset) + " entry " + std::to_string(i) +
                   " does not match the chunk's message";
      return;
    }
  }
}

// One pass over the top-level records (chunks checked and opened here, not by the stream reader).
Status observe(const ByteSource& src, Observed& o) {
  McapStreamReader stream(src, o.options, /*expand_chunks=*/false);
  Record r;
  bool done = false;
  while (true) {
    PIVOT_RETURN_IF_ERROR(stream.next(r, done));
    if (done) break;
    const std::uint64_t off = stream.record_offset();
    const bool footer = std::holds_alternative<Footer>(r);
    const std::uint64_t size = stream.good_offset() - off - (footer ? 8 : 0);
    if (o.in_summary && !footer) o.summary_records[off] = {internal::record_opcode(r), size};
    if (o.in_summary) {
      if (auto* so = std::get_if<SummaryOffset>(&r)) o.summary_offsets.push_back(*so);
      continue;
    }
    PIVOT_RETURN_IF_ERROR(count_definition(o, r, off));
    if (auto* mi = std::get_if<MessageIndex>(&r)) {
      observe_message_index(*mi, off, size, o);
      continue;
    }
    // Any other record ends the run of message indexes after a chunk.
    o.last_chunk = UINT64_MAX;
    o.last_chunk_messages.clear();
    if (const auto* c = std::get_if<Chunk>(&r)) {
      PIVOT_RETURN_IF_ERROR(observe_chunk(*c, off, size, o));
    } else if (const auto* m = std::get_if<Message>(&r)) {
      if (!o.channels.count(m->channel_id)) {
        return Status::error("message" + at(off) + " is on channel " +
                             std::to_string(m->channel_id) +
                             ", which no earlier Channel record defines");
      }
      count_message(o.stats, m->log_time, m->channel_id);
    } else if (const auto* a = std::get_if<Attachment>(&r)) {
      o.attachments.push_back(
          {off, size, a->log_time, a->create_time, a->data.size(), a->name, a->media_type});
    } else if (const auto* md = std::get_if<Metadata>(&r)) {
      o.metadata.push_back({off, size, md->name});
    } else if (std::holds_alternative<DataEnd>(r)) {
      o.in_summary = true;
    }
  }
  o.stats.schema_count = static_cast<std::uint16_t>(o.schemas.size());
  o.stats.channel_count = static_cast<std::uint32_t>(o.channels.size());
  o.stats.attachment_count = static_cast<std::uint32_t>(o.attachments.size());
  o.stats.metadata_count = static_cast<std::uint32_t>(o.metadata.size());
  return Status::ok();
}

Status mismatch(const std::string& what, std::uint64_t summary, std::uint64_t data) {
  return Status::error("summary disagrees with the data: " + what + " is " +
                       std::to_string(summary) + " in the summary but " + std::to_string(data) +
                       " in the data");
}

Status check_statistics(const Statistics& s, const Statistics& d) {
  if (s.message_count != d.message_count)
    return mismatch("message_count", s.message_count, d.message_count);
  if (s.schema_count != d.schema_count)
    return mismatch("schema_count", s.schema_count, d.schema_count);
  if (s.channel_count != d.channel_count)
    return mismatch("channel_count", s.channel_count, d.channel_count);
  if (s.attachment_count != d.attachment_count)
    return mismatch("attachment_count", s.attachment_count, d.attachment_count);
  if (s.metadata_count != d.metadata_count)
    return mismatch("metadata_count", s.metadata_count, d.metadata_count);
  if (s.chunk_count != d.chunk_count) return mismatch("chunk_count", s.chunk_count, d.chunk_count);
  if (d.message_count && s.message_start_time != d.message_start_time)
    return mismatch("message_start_time", s.message_start_time, d.message_start_time);
  if (d.message_count && s.message_end_time != d.message_end_time)
    return mismatch("message_end_time", s.message_end_time, d.message_end_time);
  for (const auto& [id, n] : d.channel_message_counts) {
    const auto it = s.channel_message_counts.find(id);
    if (it == s.channel_message_counts.end() || it->second != n) {
      return mismatch("message count of channel " + std::to_string(id),
                      it == s.channel_message_counts.end() ? 0 : it->second, n);
    }
  }
  return Status::ok();
}

// A chunk index must describe a real chunk, and its message indexes must list that chunk's
// messages. message_index_length counts the records' real lengths (padding included).
Status check_chunk_index(const ChunkIndex& ci, const Observed& o) {
  const std::string which = "chunk index for byte " + std::to_string(ci.chunk_start_offset);
  const auto found = o.chunks.find(ci.chunk_start_offset);
  if (found == o.chunks.end()) return Status::error(which + ": no chunk starts there");
  const ChunkIndex* real = &found->second.index;
  if (ci.chunk_length != real->chunk_length)
    return mismatch(which + " chunk_length", ci.chunk_length, real->chunk_length);
  if (ci.message_start_time != real->message_start_time)
    return mismatch(which + " message_start_time", ci.message_start_time, real->message_start_time);
  if (ci.message_end_time != real->message_end_time)
    return mismatch(which + " message_end_time", ci.message_end_time, real->message_end_time);
  if (ci.compressed_size != real->compressed_size)
    return mismatch(which + " compressed_size", ci.compressed_size, real->compressed_size);
  if (ci.uncompressed_size != real->uncompressed_size)
    return mismatch(which + " uncompressed_size", ci.uncompressed_size, real->uncompressed_size);
  if (ci.compression != real->compression)
    return Status::error(which + ": compression differs from the chunk's");
  if (ci.message_index_offsets.empty()) return Status::ok();  // the file chose not to index them
  for (const auto& [channel, offset] : ci.message_index_offsets) {
    const auto mi = o.message_indexes.find(offset);
    if (mi == o.message_indexes.end())
      return Status::error(which + ": no message index" + at(offset));
    if (mi->second.channel_id != channel)
      return Status::error("message index" + at(offset) + " is for another channel");
    if (!mi->second.problem.empty()) return Status::error(mi->second.problem);
    if (mi->second.chunk_offset != ci.chunk_start_offset)
      return Status::error("message index" + at(offset) + " follows another chunk than " + which);
  }
  for (std::uint16_t channel : found->second.channels) {
    if (!ci.message_index_offsets.count(channel))
      return Status::error(which + " lists no message index for channel " +
                           std::to_string(channel) + ", which has messages in the chunk");
  }
  if (ci.message_index_length != found->second.message_index_bytes) {
    return mismatch(which + " message_index_length", ci.message_index_length,
                    found->second.message_index_bytes);
  }
  return Status::ok();
}

// Each summary offset must cover exactly a run of records of its opcode.
Status check_summary_offsets(const Observed& o) {
  for (const SummaryOffset& g : o.summary_offsets) {
    std::uint64_t pos = g.group_start;
    const std::uint64_t end = g.group_start + g.group_length;
    while (pos < end) {
      const auto it = o.summary_records.find(pos);
      if (it == o.summary_records.end())
        return Status::error("summary offset group" + at(g.group_start) +
                             " does not start on a record");
      if (static_cast<std::uint8_t>(it->second.first) != g.group_opcode) {
        return Status::error("summary offset group for opcode " + std::to_string(g.group_opcode) +
                             " holds a record of opcode " +
                             std::to_string(static_cast<int>(it->second.first)) + at(pos));
      }
      pos += it->second.second;
    }
    if (pos != end)
      return Status::error("summary offset group" + at(g.group_start) + " ends inside a record");
  }
  return Status::ok();
}

template <typename T, typename Eq>
Status check_indexes(const std::vector<T>& index, const std::vector<T>& real, const char* what,
                     Eq same) {
  if (index.empty()) return Status::ok();  // the file chose not to index these
  if (index.size() != real.size())
    return mismatch(std::string("number of ") + what, index.size(), real.size());
  for (std::size_t i = 0; i < index.size(); ++i) {
    if (!same(index[i], real[i]))
      return Status::error(std::string(what) + " " + std::to_string(i) + at(index[i].offset) +
                           " does not match the record");
  }
  return Status::ok();
}

}  // namespace

Status validate_mcap(const std::string& path) {
  FileSource src;
  PIVOT_RETURN_IF_ERROR(src.open(path));
  return validate_mcap(src);
}

Status validate_mcap(const ByteSource& src, const ReaderOptions& options) {
  ReaderOptions opt = options;
  opt.check_crcs = true;  // validation checks every CRC
  Observed o;
  o.options = opt;
  PIVOT_RETURN_IF_ERROR(observe(src, o));
  McapReader reader;
  PIVOT_RETURN_IF_ERROR(reader.open(src, opt));
  if (reader.statistics()) PIVOT_RETURN_IF_ERROR(check_statistics(*reader.statistics(), o.stats));
  for (const ChunkIndex& ci : reader.chunk_indexes())
    PIVOT_RETURN_IF_ERROR(check_chunk_index(ci, o));
  if (reader.has_summary() && reader.chunk_indexes().size() != o.chunks.size()) {
    return mismatch("number of chunk indexes", reader.chunk_indexes().size(), o.chunks.size());
  }
  PIVOT_RETURN_IF_ERROR(check_indexes(
      reader.attachment_indexes(), o.attachments, "attachment index",
      [](const AttachmentIndex& a, const AttachmentIndex& b) {
        return std::tie(a.offset, a.length, a.log_time, a.create_time, a.data_size, a.name,
                        a.media_type) == std::tie(b.offset, b.length, b.log_time, b.create_time,
                                                  b.data_size, b.name, b.media_type);
      }));
  PIVOT_RETURN_IF_ERROR(check_indexes(reader.metadata_indexes(), o.metadata, "metadata index",
                                      [](const MetadataIndex& a, const MetadataIndex& b) {
                                        return std::tie(a.offset, a.length, a.name) ==
                                               std::tie(b.offset, b.length, b.name);
                                      }));
  return check_summary_offsets(o);
}

// --- recover ----------------------------------------------------------------------------------

namespace {

// Copies records into the writer, renumbering ids as the writer assigns them.
struct Copier {
  McapWriter& writer;
  RecoveryReport& report;
  std::map<std::uint16_t, std::uint16_t> schema_ids, channel_ids;

  Status copy(const Record& r) {
    if (const auto* s = std::get_if<Schema>(&r)) {
      if (schema_ids.count(s->id)) return Status::ok();
      std::uint16_t id = 0;
      PIVOT_RETURN_IF_ERROR(writer.add_schema(s->name, s->encoding, s->data, id));
      schema_ids[s->id] = id;
      ++report.schemas;
    } else if (const auto* c = std::get_if<Channel>(&r)) {
      if (channel_ids.count(c->id)) return Status::ok();
      std::uint16_t id = 0;
      const std::uint16_t schema = c->schema_id ? schema_ids[c->schema_id] : 0;
      PIVOT_RETURN_IF_ERROR(
          writer.add_channel(schema, c->topic, c->message_encoding, c->metadata, id));
      channel_ids[c->id] = id;
      ++report.channels;
    } else if (const auto* m = std::get_if<Message>(&r)) {
      const auto id = channel_ids.find(m->channel_id);
      if (id == channel_ids.end())
        return Status::error("message on channel " + std::to_string(m->channel_id) +
                             " before its Channel record");
      PIVOT_RETURN_IF_ERROR(
          writer.write({id->second, m->sequence, m->log_time, m->publish_time, m->data}));
      ++report.messages;
    } else if (const auto* a = std::get_if<Attachment>(&r)) {
      PIVOT_RETURN_IF_ERROR(writer.write_attachment(*a));
      ++report.attachments;
    } else if (const auto* md = std::get_if<Metadata>(&r)) {
      PIVOT_RETURN_IF_ERROR(writer.write_metadata(*md));
      ++report.metadata;
    }
    return Status::ok();
  }
};

// The compression of the input's first chunk, so the recovered file is alike.
Compression first_chunk_compression(const ByteSource& src) {
  McapStreamReader stream(src, {}, false);
  Record r;
  bool done = false;
  while (stream.next(r, done).is_ok() && !done) {
    if (const auto* c = std::get_if<Chunk>(&r)) {
      if (c->compression == "lz4") return Compression::kLz4;
      if (c->compression == "zstd") return Compression::kZstd;
      return Compression::kNone;
    }
  }
  return Compression::kZstd;
}

}  // namespace

Status recover_mcap(const std::string& in, const std::string& out, RecoveryReport& report) {
  report = RecoveryReport{};
  FileSource src;
  PIVOT_RETURN_IF_ERROR(src.open(in));
  FileSink sink;
  PIVOT_RETURN_IF_ERROR(sink.open(out));
  return recover_mcap(src, sink, report);
}

Status recover_mcap(const ByteSource& src, Sink& out, RecoveryReport& report) {
  report = RecoveryReport{};
  WriterOptions options;
  options.compression = first_chunk_compression(src);
  McapWriter writer;
  PIVOT_RETURN_IF_ERROR(writer.open(out, options));
  Copier copier{writer, report, {}, {}};
  McapStreamReader stream(src);
  Record r;
  bool done = false;
  while (true) {
    const Status s = stream.next(r, done);
    if (!s.is_ok()) {
      report.stopped_because = s.message();
      break;
    }
    if (done) break;
    PIVOT_RETURN_IF_ERROR(copier.copy(r).with_context("recovering record at byte " +
                                                      std::to_string(stream.record_offset())));
  }
  report.good_bytes = stream.good_offset();
  report.chunks = stream.chunks_read();
  PIVOT_RETURN_IF_ERROR(writer.close());
  return Status::ok();
}

}  // namespace pivot::logs
