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
#include "compression.hpp"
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

// One decompressed chunk's matching messages (views into its records), in log-time order; a cursor
// for the merge.
struct LoadedChunk {
  ByteBuffer records;
  std::vector<MessageView> messages;
  std::size_t next = 0;
  std::size_t order = 0;  // position of the chunk in file order, for ties
};

}  // namespace

// --- McapReader -------------------------------------------------------------------------------

McapReader::~McapReader() = default;

Status McapReader::open(const std::string& path, ReaderOptions options) {
  auto file = std::make_unique<FileSource>();
  PIVOT_RETURN_IF_ERROR(file->open(path));
  owned_ = std::move(file);
  return open(*owned_, options);
}

Status McapReader::add_schema(Schema schema, std::uint64_t offset) {
  if (schema.id == 0) return Status::error("Schema" + at(offset) + " has the reserved id 0");
  auto [it, fresh] = schemas_.emplace(schema.id, schema);
  if (!fresh && !(it->second == schema)) {
    return Status::error("duplicate schema id " + std::to_string(schema.id) + at(offset) +
                         " differs from the earlier one");
  }
  return Status::ok();
}

Status McapReader::add_channel(Channel channel, std::uint64_t offset) {
  if (channel.schema_id != 0 && !schemas_.count(channel.schema_id)) {
    return Status::error("Channel " + std::to_string(channel.id) + at(offset) +
                         " names unknown schema " + std::to_string(channel.schema_id));
  }
  auto [it, fresh] = channels_.emplace(channel.id, channel);
  if (!fresh && !(it->second == channel)) {
    return Status::error("duplicate channel id " + std::to_string(channel.id) + at(offset) +
                         " differs from the earlier one");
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
  return load_summary();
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
  if (footer.summary_start == 0) return scan_without_summary();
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
  if (messages_possible && (chunk_indexes_.empty() || !saw_channels)) return scan_without_summary();
  for (const ChunkIndex& ci : chunk_indexes_) {
    if (ci.chunk_start_offset > footer.summary_start ||
        ci.chunk_length > footer.summary_start - ci.chunk_start_offset) {
      return Status::error("chunk index points" + at(ci.chunk_start_offset) +
                           " past the data section");
    }
  }
  has_summary_ = true;
  return Status::ok();
}

Status McapReader::scan_without_summary() {
  McapStreamReader stream(*source_, options_);
  Record r;
  bool done = false;
  chunk_indexes_.clear();
  while (true) {
    PIVOT_RETURN_IF_ERROR(stream.next(r, done));
    if (done) break;
    const std::uint64_t off = stream.record_offset();
    if (auto* s = std::get_if<Schema>(&r))
      PIVOT_RETURN_IF_ERROR(add_schema(std::move(*s), off));
    else if (auto* c = std::get_if<Channel>(&r))
      PIVOT_RETURN_IF_ERROR(add_channel(std::move(*c), off));
    else if (auto* m = std::get_if<Message>(&r)) {
      if (!channels_.count(m->channel_id)) {
        return Status::error("message" + at(off) + " is on unknown channel " +
                             std::to_string(m->channel_id));
      }
      scanned_messages_.push_back(std::move(*m));
    } else if (auto* st = std::get_if<Statistics>(&r))
      statistics_ = std::move(*st);
  }
  std::stable_sort(scanned_messages_.begin(), scanned_messages_.end(),
                   [](const Message& a, const Message& b) { return a.log_time < b.log_time; });
  return Status::ok();
}

Status McapReader::read_messages(const ReadMessagesOptions& options,
                                 const std::function<bool(const MessageEvent&)>& on_message) const {
  if (!source_) return Status::error("read_messages: reader is not open");
  std::set<std::uint16_t> wanted;
  for (const auto& [id, ch] : channels_) {
    if (options.topics.empty() ||
        std::find(options.topics.begin(), options.topics.end(), ch.topic) != options.topics.end()) {
      wanted.insert(id);
    }
  }
  if (!has_summary_) {
    for (const Message& m : scanned_messages_) {
      if (!wanted.count(m.channel_id) || m.log_time < options.start_time ||
          m.log_time >= options.end_time)
        continue;
      const Channel& ch = channels_.at(m.channel_id);
      const auto s = schemas_.find(ch.schema_id);
      const MessageView view{m.channel_id, m.sequence, m.log_time, m.publish_time, m.data};
      if (!on_message({view, ch, s == schemas_.end() ? nullptr : &s->second})) break;
    }
    return Status::ok();
  }
  return read_indexed(options, on_message);
}

namespace {

// Reads, checks and decompresses the chunk at `ci`, keeping views of the messages that match.
Status load_chunk(const ByteSource& src, const ReaderOptions& opt, const ChunkIndex& ci,
                  const std::set<std::uint16_t>& wanted, const ReadMessagesOptions& filter,
                  ByteBuffer& raw, LoadedChunk& out) {
  const std::uint64_t off = ci.chunk_start_offset;
  PIVOT_RETURN_IF_ERROR(read_record_at(src, off, off + ci.chunk_length, opt, Opcode::kChunk, raw));
  internal::Cursor c({raw.data(), raw.size()}, off + kRecordPrefix, "Chunk");
  std::uint64_t start = 0, end = 0, usize = 0, csize = 0;
  std::uint32_t crc = 0;
  std::string compression;
  PIVOT_RETURN_IF_ERROR(c.u64(start, "message_start_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(end, "message_end_time"));
  PIVOT_RETURN_IF_ERROR(c.u64(usize, "uncompressed_size"));
  PIVOT_RETURN_IF_ERROR(c.u32(crc, "uncompressed_crc"));
  PIVOT_RETURN_IF_ERROR(c.string(compression, "compression"));
  PIVOT_RETURN_IF_ERROR(c.u64(csize, "records"));
  if (csize > c.remaining())
    return c.fail("records", "length " + std::to_string(csize) + " runs past the record");
  if (usize > opt.max_chunk_uncompressed_size) {
    return Status::error("absurd uncompressed_size " + std::to_string(usize) + " in chunk" +
                         at(off));
  }
  const ByteView compressed(raw.data() + (raw.size() - c.remaining()),
                            static_cast<std::size_t>(csize));
  // Uncompressed records are used where they lie in the raw buffer, which the chunk then keeps.
  ByteView records;
  if (compression.empty()) {
    if (usize != csize)
      return Status::error("uncompressed chunk" + at(off) + " holds " + std::to_string(csize) +
                           " bytes but says " + std::to_string(usize));
    records = compressed;
  } else {
    PIVOT_RETURN_IF_ERROR(internal::decompress(compression, compressed, usize, out.records, off));
    records = {out.records.data(), out.records.size()};
  }
  if (opt.check_crcs && crc != 0 && crc32(records.data(), records.size()) != crc) {
    return Status::error("chunk CRC mismatch in chunk" + at(off));
  }
  // Walk the records; only messages are kept (schemas and channels came from the summary).
  for (std::size_t pos = 0; pos < records.size();) {
    if (records.size() - pos < kRecordPrefix)
      return Status::error("truncated record inside chunk" + at(off));
    std::uint64_t len = 0;
    std::memcpy(&len, records.data() + pos + 1, 8);
    if (len > records.size() - pos - kRecordPrefix)
      return Status::error("record inside chunk" + at(off) + " runs past the chunk");
    if (records[pos] == static_cast<std::uint8_t>(Opcode::kMessage)) {
      if (len < 22)
        return Status::error("message inside chunk" + at(off) +
                             " is shorter than its fixed fields");
      const std::uint8_t* p = records.data() + pos + kRecordPrefix;
      MessageView m;
      std::memcpy(&m.channel_id, p, 2);
      std::memcpy(&m.sequence, p + 2, 4);
      std::memcpy(&m.log_time, p + 6, 8);
      std::memcpy(&m.publish_time, p + 14, 8);
      m.data = ByteView(p + 22, static_cast<std::size_t>(len - 22));
      if (wanted.count(m.channel_id) && m.log_time >= filter.start_time &&
          m.log_time < filter.end_time) {
        out.messages.push_back(m);
      }
    }
    pos += kRecordPrefix + static_cast<std::size_t>(len);
  }
  if (compression.empty()) std::swap(out.records, raw);  // keep the bytes the views point into
  std::stable_sort(
      out.messages.begin(), out.messages.end(),
      [](const MessageView& a, const MessageView& b) { return a.log_time < b.log_time; });
  return Status::ok();
}

}  // namespace

Status McapReader::read_indexed(const ReadMessagesOptions& options,
                                const std::function<bool(const MessageEvent&)>& on_message) const {
  std::set<std::uint16_t> wanted;
  for (const auto& [id, ch] : channels_) {
    if (options.topics.empty() ||
        std::find(options.topics.begin(), options.topics.end(), ch.topic) != options.topics.end()) {
      wanted.insert(id);
    }
  }
  // Chunks that can hold a wanted message in the time range, by start time (then file order).
  std::vector<const ChunkIndex*> chunks;
  for (const ChunkIndex& ci : chunk_indexes_) {
    if (ci.message_end_time < options.start_time || ci.message_start_time >= options.end_time)
      continue;
    const auto& mio = ci.message_index_offsets;
    const bool skippable =
        !mio.empty() && std::none_of(mio.begin(), mio.end(),
                                     [&](const auto& kv) { return wanted.count(kv.first) > 0; });
    if (!skippable) chunks.push_back(&ci);
  }
  std::stable_sort(chunks.begin(), chunks.end(), [](const ChunkIndex* a, const ChunkIndex* b) {
    return std::tie(a->message_start_time, a->chunk_start_offset) <
           std::tie(b->message_start_time, b->chunk_start_offset);
  });

  // k-way merge: a chunk is loaded once the merge reaches its start time.
  std::vector<LoadedChunk> loaded(chunks.size());
  auto later = [&](std::size_t a, std::size_t b) {
    const MessageView& ma = loaded[a].messages[loaded[a].next];
    const MessageView& mb = loaded[b].messages[loaded[b].next];
    if (ma.log_time != mb.log_time) return ma.log_time > mb.log_time;
    return chunks[a]->chunk_start_offset > chunks[b]->chunk_start_offset;
  };
  std::priority_queue<std::size_t, std::vector<std::size_t>, decltype(later)> heap(later);
  ByteBuffer raw;
  std::size_t next_chunk = 0;
  while (true) {
    while (next_chunk < chunks.size() &&
           (heap.empty() || chunks[next_chunk]->message_start_time <=
                                loaded[heap.top()].messages[loaded[heap.top()].next].log_time)) {
      LoadedChunk& lc = loaded[next_chunk];
      PIVOT_RETURN_IF_ERROR(
          load_chunk(*source_, options_, *chunks[next_chunk], wanted, options, raw, lc));
      if (!lc.messages.empty()) heap.push(next_chunk);
      ++next_chunk;
    }
    if (heap.empty()) break;
    const std::size_t top = heap.top();
    heap.pop();
    LoadedChunk& lc = loaded[top];
    const MessageView& m = lc.messages[lc.next];
    const auto ch = channels_.find(m.channel_id);
    if (ch == channels_.end()) {
      return Status::error("message in chunk" + at(chunks[top]->chunk_start_offset) +
                           " is on unknown channel " + std::to_string(m.channel_id));
    }
    const auto s = schemas_.find(ch->second.schema_id);
    if (!on_message({m, ch->second, s == schemas_.end() ? nullptr : &s->second}))
      return Status::ok();
    if (++lc.next < lc.messages.size()) {
      heap.push(top);
    } else {
      lc = LoadedChunk{};  // release the chunk's memory
    }
  }
  return Status::ok();
}

Status McapReader::read_attachment(const AttachmentIndex& index, Attachment& out) const {
  if (!source_) return Status::error("read_attachment: reader is not open");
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
  ByteBuffer body;
  PIVOT_RETURN_IF_ERROR(read_record_at(*source_, index.offset, index.offset + index.length,
                                       options_, Opcode::kMetadata, body));
  return parse_body(Opcode::kMetadata, body, index.offset, out);
}

}  // namespace pivot::logs
