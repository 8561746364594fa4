// Indexed reading through the summary section; sources.
#include "pivot/logs/mcap_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <queue>
#include <set>
#include <tuple>

#include "byte_buffer.hpp"
#include "mcap_chunk.hpp"
#include "mcap_codec.hpp"
#include "pivot/logs/crc32.hpp"

namespace pivot::logs {

using internal::ByteBuffer;
using internal::kRecordPrefix;

// --- sources ----------------------------------------------------------------------------------

FileSource::~FileSource() {
  if (fd_ >= 0) ::close(fd_);
}

Status FileSource::open(const std::string& path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) return Status::error("cannot open " + path + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0)
    return Status::error("cannot stat " + path + ": " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) return Status::error(path + " is not a regular file");
  size_ = static_cast<std::uint64_t>(st.st_size);
  path_ = path;
  return Status::ok();
}

Status FileSource::read(std::uint64_t offset, std::size_t size, std::uint8_t* out) const {
  while (size > 0) {
    const ssize_t n = ::pread(fd_, out, size, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Status::error("reading " + path_ + ": " + std::strerror(errno));
    if (n == 0) return Status::error("reading " + path_ + ": file shrank while being read");
    out += n;
    offset += static_cast<std::uint64_t>(n);
    size -= static_cast<std::size_t>(n);
  }
  return Status::ok();
}

Status MemorySource::read(std::uint64_t offset, std::size_t size, std::uint8_t* out) const {
  if (offset > bytes_.size() || size > bytes_.size() - offset) {
    return Status::error("read of " + std::to_string(size) + " bytes at " + std::to_string(offset) +
                         " past the end of the buffer");
  }
  if (size) std::memcpy(out, bytes_.data() + offset, size);
  return Status::ok();
}

// --- helpers ----------------------------------------------------------------------------------

namespace {

constexpr std::uint64_t kFooterRecordSize = kRecordPrefix + 8 + 8 + 4;

std::string at(std::uint64_t offset) { return " at byte " + std::to_string(offset); }

std::string hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

// Reads one whole record at `offset` whose end must not pass `limit`; checks its opcode.
Status read_record_at(const ByteSource& src, std::uint64_t offset, std::uint64_t limit,
                      const ReaderOptions& opt, Opcode want, ByteBuffer& body) {
  limit = std::min(limit, src.size());
  if (offset > limit || limit - offset < kRecordPrefix) {
    return Status::error("index points" + at(offset) + " past the end of the data");
  }
  std::uint8_t prefix[kRecordPrefix];
  PIVOT_RETURN_IF_ERROR(src.read(offset, kRecordPrefix, prefix));
  std::uint64_t len = 0;
  std::memcpy(&len, prefix + 1, 8);
  if (prefix[0] != static_cast<std::uint8_t>(want)) {
    return Status::error("index points" + at(offset) + " to opcode " + std::to_string(prefix[0]) +
                         ", expected " + std::to_string(static_cast<int>(want)));
  }
  if (len > limit - offset - kRecordPrefix) {
    return Status::error("record" + at(offset) + " has length " + std::to_string(len) +
                         " past the end of the data");
  }
  if (len > opt.max_record_size)
    return Status::error("absurd record length " + std::to_string(len) + at(offset));
  body.resize(static_cast<std::size_t>(len));
  return src.read(offset + kRecordPrefix, body.size(), body.data());
}

template <typename T>
Status parse_body(Opcode op, const ByteBuffer& body, std::uint64_t offset, T& out) {
  Record r;
  PIVOT_RETURN_IF_ERROR(
      internal::parse_record(static_cast<std::uint8_t>(op), {body.data(), body.size()}, offset, r));
  out = std::move(std::get<T>(r));
  return Status::ok();
}

// One loaded chunk's matching messages (views into `records` or the raw buffer it kept), in
// log-time order for the merge; a cursor.
struct LoadedChunk {
  ByteBuffer records;
  std::vector<MessageView> messages;
  std::size_t next = 0;
  std::uint64_t bytes = 0;  // held in memory, counted against max_merge_bytes
};

}  // namespace

// What read_messages delivers: the wanted channels, the chunks that may hold wanted messages and
// the wanted messages outside chunks.
struct McapReader::Selection {
  const ReadMessagesOptions& filter;
  std::set<std::uint16_t> wanted;
  std::vector<const ChunkIndex*> chunks;
  std::vector<const LooseMessage*> loose;
};

// --- McapReader: opening ----------------------------------------------------------------------

McapReader::~McapReader() = default;

Status McapReader::open(const std::string& path, ReaderOptions options) {
  auto file = std::make_unique<FileSource>();
  PIVOT_RETURN_IF_ERROR(file->open(path));
  owned_ = std::move(file);
  return open(*owned_, options);
}

Status McapReader::add_schema(Schema schema, std::uint64_t offset) {
  if (schema.id == 0) return Status::error("Schema" + at(offset) + " has the reserved id 0");
  const auto it = schemas_.find(schema.id);
  if (it == schemas_.end()) {
    schemas_.emplace(schema.id, std::move(schema));
  } else if (!(it->second == schema)) {
    return Status::error("duplicate schema id " + std::to_string(schema.id) + at(offset) +
                         " differs from the earlier one");
  }
  return Status::ok();
}

Status McapReader::add_channel(Channel channel, std::uint64_t offset) {
  const auto it = channels_.find(channel.id);
  if (it == channels_.end()) {
    channels_.emplace(channel.id, std::move(channel));
  } else if (!(it->second == channel)) {
    return Status::error("duplicate channel id " + std::to_string(channel.id) + at(offset) +
                         " differs from the earlier one");
  }
  return Status::ok();
}

Status McapReader::check_channel_schemas() const {
  for (const auto& [id, ch] : channels_) {
    if (ch.schema_id != 0 && !schemas_.count(ch.schema_id)) {
      return Status::error("Channel " + std::to_string(id) + " (" + ch.topic + ") names schema " +
                           std::to_string(ch.schema_id) + ", which the file does not define");
    }
  }
  return Status::ok();
}

Status McapReader::open(const ByteSource& source, ReaderOptions options) {
  source_ = &source;
  options_ = options;
  const std::uint64_t size = source.size();
  std::uint8_t magic[8];
  if (size < 8 + kRecordPrefix + kFooterRecordSize + 8) {
    return Status::error("not a complete MCAP file: only " + std::to_string(size) + " bytes");
  }
  PIVOT_RETURN_IF_ERROR(source.read(0, 8, magic));
  if (std::memcmp(magic, kMcapMagic, 8) != 0)
    return Status::error("not an MCAP file: bad magic at byte 0");
  PIVOT_RETURN_IF_ERROR(source.read(size - 8, 8, magic));
  if (std::memcmp(magic, kMcapMagic, 8) != 0) {
    return Status::error("bad closing magic" + at(size - 8) + " (truncated file? try recovery)");
  }
  ByteBuffer body;
  PIVOT_RETURN_IF_ERROR(
      read_record_at(source, 8, size, options_, Opcode::kHeader, body).with_context("header"));
  PIVOT_RETURN_IF_ERROR(parse_body(Opcode::kHeader, body, 8, header_));
  PIVOT_RETURN_IF_ERROR(load_summary());
  return check_channel_schemas();
}

Status McapReader::load_summary() {
  const ByteSource& src = *source_;
  const std::uint64_t footer_at = src.size() - 8 - kFooterRecordSize;
  ByteBuffer body;
  PIVOT_RETURN_IF_ERROR(
      read_record_at(src, footer_at, src.size() - 8, options_, Opcode::kFooter, body)
          .with_context("footer"));
  Footer footer;
  PIVOT_RETURN_IF_ERROR(parse_body(Opcode::kFooter, body, footer_at, footer));
  if (footer.summary_start == 0) return scan(/*keep_messages=*/true);
  if (footer.summary_start < 8 || footer.summary_start > footer_at) {
    return Status::error("footer" + at(footer_at) + " puts the summary at byte " +
                         std::to_string(footer.summary_start) + ", outside the file");
  }
  // The summary and the footer up to its CRC, in one read; the CRC covers exactly these bytes.
  ByteBuffer summary;
  summary.resize(static_cast<std::size_t>(footer_at + kRecordPrefix + 16 - footer.summary_start));
  PIVOT_RETURN_IF_ERROR(src.read(footer.summary_start, summary.size(), summary.data()));
  if (options_.check_crcs && footer.summary_crc != 0) {
    const std::uint32_t got = crc32(summary.data(), summary.size());
    if (got != footer.summary_crc) {
      return Status::error("summary CRC mismatch: footer" + at(footer_at) + " says " +
                           hex(footer.summary_crc) + ", summary gives " + hex(got));
    }
  }
  const std::size_t end = static_cast<std::size_t>(footer_at - footer.summary_start);
  std::size_t pos = 0;
  bool saw_channels = false;
  while (pos < end) {
    const std::uint64_t off = footer.summary_start + pos;
    if (end - pos < kRecordPrefix) return Status::error("truncated summary record" + at(off));
    std::uint64_t len = 0;
    std::memcpy(&len, summary.data() + pos + 1, 8);
    if (len > end - pos - kRecordPrefix)
      return Status::error("summary record" + at(off) + " runs past the footer");
    Record r;
    PIVOT_RETURN_IF_ERROR(internal::parse_record(
        summary.data()[pos], {summary.data() + pos + kRecordPrefix, static_cast<std::size_t>(len)},
        off, r));
    if (auto* s = std::get_if<Schema>(&r))
      PIVOT_RETURN_IF_ERROR(add_schema(std::move(*s), off));
    else if (auto* c = std::get_if<Channel>(&r)) {
      PIVOT_RETURN_IF_ERROR(add_channel(std::move(*c), off));
      saw_channels = true;
    } else if (auto* ci = std::get_if<ChunkIndex>(&r))
      chunk_indexes_.push_back(std::move(*ci));
    else if (auto* ai = std::get_if<AttachmentIndex>(&r))
      attachment_indexes_.push_back(std::move(*ai));
    else if (auto* mi = std::get_if<MetadataIndex>(&r))
      metadata_indexes_.push_back(std::move(*mi));
    else if (auto* st = std::get_if<Statistics>(&r))
      statistics_ = std::move(*st);
    pos += kRecordPrefix + static_cast<std::size_t>(len);
  }
  // Without chunk indexes, or without the channels they refer to, only a scan finds the messages.
  const bool messages_possible = !statistics_ || statistics_->message_count > 0;
  if (messages_possible && (chunk_indexes_.empty() || !saw_channels))
    return scan(/*keep_messages=*/true);
  for (const ChunkIndex& ci : chunk_indexes_) {
    if (ci.chunk_start_offset > footer.summary_start ||
        ci.chunk_length > footer.summary_start - ci.chunk_start_offset) {
      return Status::error("chunk index points" + at(ci.chunk_start_offset) +
                           " past the data section");
    }
  }
  has_summary_ = true;
  // Channels repeated in the summary without their schemas: the schemas are in the data section.
  if (check_channel_schemas().is_ok()) return Status::ok();
  return scan(/*keep_messages=*/false);
}

// Collects schemas and channels from a chunk and, to read from the scan, where its messages are.
Status McapReader::scan_chunk(const Chunk& chunk, std::uint64_t offset, std::uint64_t length,
                              bool keep_messages, ByteBuffer& scratch) {
  ByteView records;
  const internal::ChunkView view = internal::chunk_view(chunk);
  PIVOT_RETURN_IF_ERROR(internal::open_chunk(view, offset, options_, scratch, records));
  internal::ChunkWalker walker(records, offset);
  ChunkIndex ci{UINT64_MAX,
                0,
                offset,
                length,
                {},
                0,
                chunk.compression,
                chunk.records.size(),
                chunk.uncompressed_size};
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
      if (!channels_.count(m.channel_id)) {
        return Status::error("message at offset " + std::to_string(pos) + " of chunk" + at(offset) +
                             " is on unknown channel " + std::to_string(m.channel_id));
      }
      ci.message_start_time = std::min(ci.message_start_time, m.log_time);
      ci.message_end_time = std::max(ci.message_end_time, m.log_time);
      ci.message_index_offsets[m.channel_id] = 0;  // the channels it holds, for skipping
      continue;
    }
    Record r;
    PIVOT_RETURN_IF_ERROR(internal::parse_record(op, body, offset, r)
                              .with_context("in chunk at byte " + std::to_string(offset)));
    if (auto* s = std::get_if<Schema>(&r)) PIVOT_RETURN_IF_ERROR(add_schema(std::move(*s), offset));
    if (auto* c = std::get_if<Channel>(&r))
      PIVOT_RETURN_IF_ERROR(add_channel(std::move(*c), offset));
  }
  if (keep_messages && !ci.message_index_offsets.empty()) scanned_chunks_.push_back(std::move(ci));
  return Status::ok();
}

// One pass over the file, one chunk in memory at a time. With `keep_messages`, messages are later
// read from what the scan found instead of from the summary.
Status McapReader::scan(bool keep_messages) {
  McapStreamReader stream(*source_, options_, /*expand_chunks=*/false);
  Record r;
  bool done = false;
  scanned_chunks_.clear();
  loose_messages_.clear();
  ByteBuffer scratch;
  while (true) {
    PIVOT_RETURN_IF_ERROR(stream.next(r, done));
    if (done) break;
    const std::uint64_t off = stream.record_offset();
    if (auto* s = std::get_if<Schema>(&r))
      PIVOT_RETURN_IF_ERROR(add_schema(std::move(*s), off));
    else if (auto* c = std::get_if<Channel>(&r))
      PIVOT_RETURN_IF_ERROR(add_channel(std::move(*c), off));
    else if (const auto* chunk = std::get_if<Chunk>(&r)) {
      PIVOT_RETURN_IF_ERROR(
          scan_chunk(*chunk, off, stream.good_offset() - off, keep_messages, scratch));
    } else if (const auto* m = std::get_if<Message>(&r)) {
      if (!channels_.count(m->channel_id)) {
        return Status::error("message" + at(off) + " is on unknown channel " +
                             std::to_string(m->channel_id));
      }
      if (keep_messages) {
        loose_messages_.push_back(
            {m->log_time, off, stream.good_offset() - off - kRecordPrefix, m->channel_id});
      }
    } else if (auto* st = std::get_if<Statistics>(&r); st && !statistics_) {
      statistics_ = std::move(*st);
    }
  }
  if (keep_messages) read_from_scan_ = true;
  return Status::ok();
}

// --- McapReader: reading ----------------------------------------------------------------------

namespace {

// Reads, checks and opens the chunk at `ci`, keeping views of the messages that match; when they
// are a small part of the chunk they are copied out and the chunk's buffer is released.
Status load_chunk(const ByteSource& src, const ReaderOptions& opt, const ChunkIndex& ci,
                  const std::map<std::uint16_t, Channel>& channels,
                  const std::set<std::uint16_t>& wanted, const ReadMessagesOptions& filter,
                  ByteBuffer& raw, LoadedChunk& out) {
  const std::uint64_t off = ci.chunk_start_offset;
  if (ci.uncompressed_size > opt.max_chunk_uncompressed_size ||
      ci.chunk_length >
          opt.max_chunk_uncompressed_size + (opt.max_chunk_uncompressed_size >> 4) + (1u << 16)) {
    return Status::error("absurd chunk size in the chunk index for the chunk" + at(off) +
                         ": uncompressed_size " + std::to_string(ci.uncompressed_size) +
                         ", chunk_length " + std::to_string(ci.chunk_length) + " (limit " +
                         std::to_string(opt.max_chunk_uncompressed_size) +
                         ", ReaderOptions::max_chunk_uncompressed_size)");
  }
  if (ci.chunk_length > UINT64_MAX - off)
    return Status::error("chunk index for the chunk" + at(off) + " has an absurd chunk_length");
  PIVOT_RETURN_IF_ERROR(read_record_at(src, off, off + ci.chunk_length, opt, Opcode::kChunk, raw));
  internal::ChunkView view;
  PIVOT_RETURN_IF_ERROR(internal::parse_chunk_view({raw.data(), raw.size()}, off, view));
  ByteView records;
  PIVOT_RETURN_IF_ERROR(internal::open_chunk(view, off, opt, out.records, records));
  internal::ChunkWalker walker(records, off);
  std::uint64_t wanted_bytes = 0;
  while (true) {
    std::uint8_t op = 0;
    ByteView body;
    std::uint64_t pos = 0;
    bool done = false;
    PIVOT_RETURN_IF_ERROR(walker.next(op, body, pos, done));
    if (done) break;
    if (op != static_cast<std::uint8_t>(Opcode::kMessage)) continue;
    MessageView m;
    PIVOT_RETURN_IF_ERROR(internal::parse_message_view(body, off, m));
    if (!channels.count(m.channel_id)) {
      return Status::error("message at offset " + std::to_string(pos) + " of chunk" + at(off) +
                           " is on unknown channel " + std::to_string(m.channel_id));
    }
    if (wanted.count(m.channel_id) && m.log_time >= filter.start_time &&
        m.log_time < filter.end_time) {
      out.messages.push_back(m);
      wanted_bytes += m.data.size();
    }
  }
  if (wanted_bytes < records.size() / 2) {
    // Copy the few wanted messages out; the chunk's buffer goes.
    ByteBuffer kept;
    kept.reserve(static_cast<std::size_t>(wanted_bytes));
    for (MessageView& m : out.messages) {
      const std::size_t at_byte = kept.size();
      kept.put_bytes(m.data.data(), m.data.size());
      m.data = ByteView(kept.data() + at_byte, m.data.size());
    }
    out.records = std::move(kept);
  } else if (view.compression.empty()) {
    std::swap(out.records, raw);  // keep the bytes the views point into
  }
  out.bytes = out.records.capacity();
  if (filter.order == MessageOrder::kLogTime) {
    std::stable_sort(
        out.messages.begin(), out.messages.end(),
        [](const MessageView& a, const MessageView& b) { return a.log_time < b.log_time; });
  }
  return Status::ok();
}

}  // namespace

Status McapReader::read_messages(const ReadMessagesOptions& options,
                                 const std::function<bool(const MessageEvent&)>& on_message) const {
  if (!source_) return Status::error("read_messages: reader is not open");
  Selection sel{options, {}, {}, {}};
  for (const auto& [id, ch] : channels_) {
    if (options.topics.empty() ||
        std::find(options.topics.begin(), options.topics.end(), ch.topic) != options.topics.end()) {
      sel.wanted.insert(id);
    }
  }
  for (const ChunkIndex& ci : read_from_scan_ ? scanned_chunks_ : chunk_indexes_) {
    if (ci.message_end_time < options.start_time || ci.message_start_time >= options.end_time)
      continue;
    const auto& mio = ci.message_index_offsets;
    const bool skippable =
        !mio.empty() && std::none_of(mio.begin(), mio.end(), [&](const auto& kv) {
          return sel.wanted.count(kv.first) > 0;
        });
    if (!skippable) sel.chunks.push_back(&ci);
  }
  for (const LooseMessage& m : loose_messages_) {
    if (sel.wanted.count(m.channel_id) && m.log_time >= options.start_time &&
        m.log_time < options.end_time)
      sel.loose.push_back(&m);
  }
  if (options.order == MessageOrder::kFile) return read_in_file_order(sel, on_message);
  return read_in_log_time_order(sel, on_message);
}

namespace {

// Reads one message record outside a chunk.
Status read_loose(const ByteSource& src, std::uint64_t offset, std::uint64_t length,
                  ByteBuffer& buf, MessageView& m) {
  buf.resize(static_cast<std::size_t>(length));
  PIVOT_RETURN_IF_ERROR(src.read(offset + kRecordPrefix, buf.size(), buf.data()));
  return internal::parse_message_view({buf.data(), buf.size()}, offset, m);
}

}  // namespace

Status McapReader::read_in_file_order(
    const Selection& sel, const std::function<bool(const MessageEvent&)>& on_message) const {
  std::vector<const ChunkIndex*> chunks = sel.chunks;
  std::stable_sort(chunks.begin(), chunks.end(), [](const ChunkIndex* a, const ChunkIndex* b) {
    return a->chunk_start_offset < b->chunk_start_offset;
  });
  auto deliver = [&](const MessageView& m) {
    const Channel& ch = channels_.at(m.channel_id);
    const auto s = schemas_.find(ch.schema_id);
    return on_message({m, ch, s == schemas_.end() ? nullptr : &s->second});
  };
  ByteBuffer raw, buf;
  LoadedChunk lc;  // one chunk at a time, its buffers reused
  std::size_t next_loose = 0;
  for (const ChunkIndex* ci : chunks) {
    for (; next_loose < sel.loose.size() && sel.loose[next_loose]->offset < ci->chunk_start_offset;
         ++next_loose) {
      MessageView m;
      const LooseMessage& lm = *sel.loose[next_loose];
      PIVOT_RETURN_IF_ERROR(read_loose(*source_, lm.offset, lm.length, buf, m));
      if (!deliver(m)) return Status::ok();
    }
    lc.messages.clear();
    PIVOT_RETURN_IF_ERROR(
        load_chunk(*source_, options_, *ci, channels_, sel.wanted, sel.filter, raw, lc));
    for (const MessageView& m : lc.messages)
      if (!deliver(m)) return Status::ok();
  }
  for (; next_loose < sel.loose.size(); ++next_loose) {
    MessageView m;
    const LooseMessage& lm = *sel.loose[next_loose];
    PIVOT_RETURN_IF_ERROR(read_loose(*source_, lm.offset, lm.length, buf, m));
    if (!deliver(m)) return Status::ok();
  }
  return Status::ok();
}

Status McapReader::read_in_log_time_order(
    const Selection& sel, const std::function<bool(const MessageEvent&)>& on_message) const {
  // Chunks by start time, then file order; messages outside chunks by log time, then file order.
  std::vector<const ChunkIndex*> chunks = sel.chunks;
  std::stable_sort(chunks.begin(), chunks.end(), [](const ChunkIndex* a, const ChunkIndex* b) {
    return std::tie(a->message_start_time, a->chunk_start_offset) <
           std::tie(b->message_start_time, b->chunk_start_offset);
  });
  std::vector<const LooseMessage*> loose = sel.loose;
  std::stable_sort(loose.begin(), loose.end(), [](const LooseMessage* a, const LooseMessage* b) {
    return a->log_time < b->log_time;
  });

  // k-way merge over the loaded chunks (sources 0..n-1) and the loose messages (source n). A
  // message's key is (log time, offset of its chunk or record): file order breaks ties.
  const std::size_t loose_source = chunks.size();
  std::vector<LoadedChunk> loaded(chunks.size());
  std::size_t next_loose = 0;
  using Key = std::pair<std::uint64_t, std::uint64_t>;
  auto key = [&](std::size_t source) -> Key {
    if (source == loose_source) return {loose[next_loose]->log_time, loose[next_loose]->offset};
    return {loaded[source].messages[loaded[source].next].log_time,
            chunks[source]->chunk_start_offset};
  };
  auto later = [&](std::size_t a, std::size_t b) { return key(a) > key(b); };
  std::priority_queue<std::size_t, std::vector<std::size_t>, decltype(later)> heap(later);
  if (!loose.empty()) heap.push(loose_source);
  ByteBuffer raw, buf, spare;
  std::uint64_t held = 0;
  std::size_t next_chunk = 0;
  while (true) {
    // Load the next chunk while its earliest possible key comes before the earliest waiting one.
    while (next_chunk < chunks.size() &&
           (heap.empty() || Key{chunks[next_chunk]->message_start_time,
                                chunks[next_chunk]->chunk_start_offset} < key(heap.top()))) {
      const ChunkIndex& ci = *chunks[next_chunk];
      if (held > 0 && held + ci.uncompressed_size > options_.max_merge_bytes) {
        return Status::error(
            "chunks that overlap in log time would hold more than " +
            std::to_string(options_.max_merge_bytes) +
            " bytes in memory at once to deliver messages in log-time order (the chunk" +
            at(ci.chunk_start_offset) +
            " starts before the messages already loaded end; limit "
            "ReaderOptions::max_merge_bytes); read in file order instead");
      }
      LoadedChunk& lc = loaded[next_chunk];
      std::swap(lc.records, spare);  // reuse the last released chunk's memory
      PIVOT_RETURN_IF_ERROR(
          load_chunk(*source_, options_, ci, channels_, sel.wanted, sel.filter, raw, lc));
      if (!lc.messages.empty()) {
        heap.push(next_chunk);
        held += lc.bytes;
      } else {
        std::swap(lc.records, spare);
        lc = LoadedChunk{};
      }
      ++next_chunk;
    }
    if (heap.empty()) break;
    const std::size_t top = heap.top();
    heap.pop();
    MessageView loose_view;
    const MessageView* m = nullptr;
    if (top == loose_source) {
      const LooseMessage& lm = *loose[next_loose];
      PIVOT_RETURN_IF_ERROR(read_loose(*source_, lm.offset, lm.length, buf, loose_view));
      m = &loose_view;
    } else {
      m = &loaded[top].messages[loaded[top].next];
    }
    const Channel& ch = channels_.at(m->channel_id);
    const auto s = schemas_.find(ch.schema_id);
    if (!on_message({*m, ch, s == schemas_.end() ? nullptr : &s->second})) return Status::ok();
    if (top == loose_source) {
      if (++next_loose < loose.size()) heap.push(loose_source);
    } else if (LoadedChunk& lc = loaded[top]; ++lc.next < lc.messages.size()) {
      heap.push(top);
    } else {
      held -= lc.bytes;
      std::swap(lc.records, spare);  // release the chunk's memory (kept for the next one)
      lc = LoadedChunk{};
    }
  }
  return Status::ok();
}

Status McapReader::read_attachment(const AttachmentIndex& index, Attachment& out) const {
  if (!source_) return Status::error("read_attachment: reader is not open");
  if (index.length > UINT64_MAX - index.offset)
    return Status::error("attachment index" + at(index.offset) + " has an absurd length");
  ByteBuffer body;
  PIVOT_RETURN_IF_ERROR(read_record_at(*source_, index.offset, index.offset + index.length,
                                       options_, Opcode::kAttachment, body));
  PIVOT_RETURN_IF_ERROR(parse_body(Opcode::kAttachment, body, index.offset, out));
  if (options_.check_crcs && out.crc != 0) {
    const std::uint32_t got = crc32(body.data(), internal::attachment_crc_size(out));
    if (got != out.crc) {
      return Status::error("attachment \"" + out.name + "\"" + at(index.offset) +
                           " CRC mismatch: says " + hex(out.crc) + ", data gives " + hex(got));
    }
  }
  return Status::ok();
}

Status McapReader::read_metadata(const MetadataIndex& index, Metadata& out) const {
  if (!source_) return Status::error("read_metadata: reader is not open");
  if (index.length > UINT64_MAX - index.offset)
    return Status::error("metadata index" + at(index.offset) + " has an absurd length");
  ByteBuffer body;
  PIVOT_RETURN_IF_ERROR(read_record_at(*source_, index.offset, index.offset + index.length,
                                       options_, Opcode::kMetadata, body));
  return parse_body(Opcode::kMetadata, body, index.offset, out);
}

}  // namespace pivot::logs
