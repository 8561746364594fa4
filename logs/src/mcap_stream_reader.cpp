// Streamed reading: every record in file order, chunks expanded and checked.
#include <cstring>

#include "byte_buffer.hpp"
#include "mcap_chunk.hpp"
#include "mcap_codec.hpp"
#include "pivot/logs/crc32.hpp"
#include "pivot/logs/mcap_reader.hpp"

namespace pivot::logs {

using internal::ByteBuffer;
using internal::kRecordPrefix;

namespace {

std::string hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

}  // namespace

struct McapStreamReader::State {
  const ByteSource& src;
  ReaderOptions opt;
  bool expand;
  bool started = false;
  bool finished = false;
  bool past_data_end = false;
  std::uint64_t pos = 0;
  std::uint64_t good = 0;
  std::uint64_t last = 0;
  std::uint32_t data_crc = 0;
  ByteBuffer body;
  // The chunk being expanded: its records view `body` (uncompressed) or `chunk` (decompressed).
  ByteBuffer chunk;
  internal::ChunkWalker walker{{}, 0};
  bool in_chunk = false;
  std::uint64_t chunks_read = 0;
  std::uint64_t chunk_offset = 0;
  // Ids seen, for duplicate detection.
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;

  State(const ByteSource& s, ReaderOptions o, bool e) : src(s), opt(o), expand(e) {}

  Status start();
  Status next_in_chunk(Record& record, bool& done);
  Status next_top_level(Record& record, bool& expanded);
  Status expand_chunk(std::uint64_t offset);
  Status check_ids(const Record& record, std::uint64_t offset);
  Status finish_after_footer();
};

Status McapStreamReader::State::start() {
  std::uint8_t magic[8];
  if (src.size() < sizeof magic) {
    return Status::error("not an MCAP file: " + std::to_string(src.size()) +
                         " bytes, shorter than the magic");
  }
  PIVOT_RETURN_IF_ERROR(src.read(0, sizeof magic, magic));
  if (std::memcmp(magic, kMcapMagic, sizeof magic) != 0) {
    return Status::error("not an MCAP file: bad magic at byte 0");
  }
  data_crc = crc32(magic, sizeof magic);
  pos = good = sizeof magic;
  started = true;
  return Status::ok();
}

Status McapStreamReader::State::check_ids(const Record& record, std::uint64_t offset) {
  const std::string at = " at byte " + std::to_string(offset);
  if (const auto* s = std::get_if<Schema>(&record)) {
    if (s->id == 0) return Status::error("Schema" + at + " has the reserved id 0");
    auto [it, fresh] = schemas.emplace(s->id, *s);
    if (!fresh && !(it->second == *s)) {
      return Status::error("duplicate schema id " + std::to_string(s->id) + at +
                           " differs from the earlier one");
    }
  } else if (const auto* c = std::get_if<Channel>(&record)) {
    auto [it, fresh] = channels.emplace(c->id, *c);
    if (!fresh && !(it->second == *c)) {
      return Status::error("duplicate channel id " + std::to_string(c->id) + at +
                           " differs from the earlier one");
    }
  }
  return Status::ok();
}

Status McapStreamReader::State::expand_chunk(std::uint64_t offset) {
  internal::ChunkView view;
  PIVOT_RETURN_IF_ERROR(internal::parse_chunk_view({body.data(), body.size()}, offset, view));
  ByteView records;
  PIVOT_RETURN_IF_ERROR(internal::open_chunk(view, offset, opt, chunk, records));
  walker = internal::ChunkWalker(records, offset);
  in_chunk = true;
  chunk_offset = offset;
  ++chunks_read;
  return Status::ok();
}

// The next record inside the chunk being expanded; `done` when the chunk has no more.
Status McapStreamReader::State::next_in_chunk(Record& record, bool& done) {
  std::uint8_t op = 0;
  ByteView body_view;
  std::uint64_t at = 0;
  PIVOT_RETURN_IF_ERROR(walker.next(op, body_view, at, done));
  if (done) {
    in_chunk = false;
    return Status::ok();
  }
  PIVOT_RETURN_IF_ERROR(internal::parse_record(op, body_view, chunk_offset, record)
                            .with_context("in chunk at byte " + std::to_string(chunk_offset)));
  return check_ids(record, chunk_offset);
}

Status McapStreamReader::State::finish_after_footer() {
  std::uint8_t magic[8];
  if (src.size() - pos < sizeof magic) {
    return Status::error("file ends at byte " + std::to_string(src.size()) +
                         " inside the closing magic");
  }
  PIVOT_RETURN_IF_ERROR(src.read(pos, sizeof magic, magic));
  if (std::memcmp(magic, kMcapMagic, sizeof magic) != 0) {
    return Status::error("bad closing magic at byte " + std::to_string(pos));
  }
  pos += sizeof magic;
  finished = true;
  return Status::ok();
}

Status McapStreamReader::State::next_top_level(Record& record, bool& expanded) {
  const std::uint64_t size = src.size();
  if (pos == size)
    return Status::error("file ends at byte " + std::to_string(size) +
                         " without a footer (truncated)");
  if (size - pos < kRecordPrefix) {
    return Status::error("truncated record at byte " + std::to_string(pos) + ": " +
                         std::to_string(size - pos) + " bytes left, a record header needs 9");
  }
  std::uint8_t prefix[kRecordPrefix];
  PIVOT_RETURN_IF_ERROR(src.read(pos, kRecordPrefix, prefix));
  std::uint64_t len = 0;
  std::memcpy(&len, prefix + 1, 8);
  const std::string at = " at byte " + std::to_string(pos);
  if (len > size - pos - kRecordPrefix) {
    return Status::error("record" + at + " (opcode " + std::to_string(prefix[0]) + ") has length " +
                         std::to_string(len) + ", past the end of the file (" +
                         std::to_string(size - pos - kRecordPrefix) + " bytes left)");
  }
  if (len > opt.max_record_size) {
    return Status::error("absurd record length " + std::to_string(len) + at + " (limit " +
                         std::to_string(opt.max_record_size) + ")");
  }
  const bool expanding = expand && prefix[0] == static_cast<std::uint8_t>(Opcode::kChunk);
  if (expanding && len >= 24) {
    // Refuse an absurd decompressed size before reading the chunk's body.
    std::uint64_t usize = 0;
    PIVOT_RETURN_IF_ERROR(
        src.read(pos + kRecordPrefix + 16, 8, reinterpret_cast<std::uint8_t*>(&usize)));
    if (usize > opt.max_chunk_uncompressed_size) {
      return Status::error("absurd uncompressed_size " + std::to_string(usize) + " in chunk" + at +
                           " (limit " + std::to_string(opt.max_chunk_uncompressed_size) +
                           ", ReaderOptions::max_chunk_uncompressed_size)");
    }
  }
  body.resize(static_cast<std::size_t>(len));
  PIVOT_RETURN_IF_ERROR(src.read(pos + kRecordPrefix, body.size(), body.data()));
  if (!expanding) {
    PIVOT_RETURN_IF_ERROR(
        internal::parse_record(prefix[0], {body.data(), body.size()}, pos, record));
    PIVOT_RETURN_IF_ERROR(check_ids(record, pos));
  }
  if (const auto* a = expanding ? nullptr : std::get_if<Attachment>(&record);
      a && opt.check_crcs && a->crc != 0) {
    const std::uint32_t got = crc32(body.data(), internal::attachment_crc_size(*a));
    if (got != a->crc) {
      return Status::error("attachment \"" + a->name + "\" CRC mismatch" + at + ": file says " +
                           hex(a->crc) + ", data gives " + hex(got));
    }
  }

  // The data-section CRC covers everything before the DataEnd record.
  if (const auto* end = expanding ? nullptr : std::get_if<DataEnd>(&record)) {
    if (opt.check_crcs && end->data_section_crc != 0 && end->data_section_crc != data_crc) {
      return Status::error("data section CRC mismatch" + at + ": file says " +
                           hex(end->data_section_crc) + ", data gives " + hex(data_crc));
    }
    past_data_end = true;
  } else if (!past_data_end) {
    data_crc =
        crc32_update(crc32_update(data_crc, prefix, kRecordPrefix), body.data(), body.size());
  }
  last = pos;
  pos += kRecordPrefix + len;
  expanded = expanding;
  if (expanding) PIVOT_RETURN_IF_ERROR(expand_chunk(last));
  good = pos;
  if (!expanding && std::holds_alternative<Footer>(record)) {
    PIVOT_RETURN_IF_ERROR(finish_after_footer());
    good = pos;
  }
  return Status::ok();
}

McapStreamReader::McapStreamReader(const ByteSource& source, ReaderOptions options,
                                   bool expand_chunks)
    : s_(std::make_unique<State>(source, options, expand_chunks)) {}

McapStreamReader::~McapStreamReader() = default;

std::uint64_t McapStreamReader::record_offset() const { return s_->last; }
std::uint64_t McapStreamReader::good_offset() const { return s_->good; }
std::uint64_t McapStreamReader::chunks_read() const { return s_->chunks_read; }

Status McapStreamReader::next(Record& record, bool& done) {
  State& s = *s_;
  done = false;
  if (!s.started) PIVOT_RETURN_IF_ERROR(s.start());
  // Drain an expanded chunk first; an empty chunk yields nothing.
  while (true) {
    if (s.in_chunk) {
      bool chunk_done = false;
      PIVOT_RETURN_IF_ERROR(s.next_in_chunk(record, chunk_done));
      if (!chunk_done) return Status::ok();
    }
    if (s.finished) {
      done = true;
      return Status::ok();
    }
    bool expanded = false;
    PIVOT_RETURN_IF_ERROR(s.next_top_level(record, expanded));
    if (!expanded) return Status::ok();
  }
}

}  // namespace pivot::logs
