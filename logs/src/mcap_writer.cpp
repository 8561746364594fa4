#include "pivot/logs/mcap_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <map>
#include <tuple>
#include <vector>

#include "byte_buffer.hpp"
#include "compression.hpp"
#include "mcap_codec.hpp"
#include "pivot/logs/crc32.hpp"

namespace pivot::logs {

using internal::ByteBuffer;
using internal::encode_record;
using internal::kRecordPrefix;

// --- FileSink ---------------------------------------------------------------------------------

FileSink::~FileSink() {
  if (fd_ >= 0) ::close(fd_);
}

Status FileSink::open(const std::string& path, bool sync_on_finish) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) return Status::error("cannot create " + path + ": " + std::strerror(errno));
  path_ = path;
  sync_ = sync_on_finish;
  return Status::ok();
}

Status FileSink::write(const std::uint8_t* data, std::size_t size) {
  if (fd_ < 0) return Status::error("file sink is not open");
  // write(2) may write less than asked or be interrupted; loop until all is handed over.
  while (size > 0) {
    const ssize_t n = ::write(fd_, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Status::error("writing " + path_ + ": " + std::strerror(errno));
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return Status::ok();
}

Status FileSink::finish() {
  if (fd_ < 0) return Status::ok();
  const bool synced = !sync_ || ::fsync(fd_) == 0;
  const int closed = ::close(fd_);
  fd_ = -1;
  if (!synced || closed != 0)
    return Status::error("closing " + path_ + ": " + std::strerror(errno));
  return Status::ok();
}

// --- McapWriter state -------------------------------------------------------------------------

struct McapWriter::State {
  WriterOptions opt;
  std::unique_ptr<FileSink> owned_sink;
  Sink* sink = nullptr;
  Status failure;  // sticky sink error
  bool closed = false;

  std::uint64_t offset = 0;    // bytes handed to the sink
  std::uint32_t data_crc = 0;  // CRC of everything written so far (data section)

  std::vector<Schema> schemas;    // by id - 1
  std::vector<Channel> channels;  // by id - 1
  std::map<std::string, std::uint16_t, std::less<>> channel_by_topic;
  Statistics stats;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;

  // The open chunk (or, unchunked, the pending output).
  ByteBuffer records;
  std::uint64_t chunk_start_time = std::numeric_limits<std::uint64_t>::max();
  std::uint64_t chunk_end_time = 0;
  bool chunk_has_message = false;
  std::uint32_t records_crc = 0;  // CRC of records[0, crc_upto): kept while the bytes are in cache
  std::size_t crc_upto = 0;
  std::vector<std::vector<MessageIndexEntry>> index_by_channel;  // by channel id - 1
  std::vector<std::uint16_t> channels_in_chunk;
  std::unique_ptr<internal::Compressor> compressor;
  ByteBuffer compressed;
  ByteBuffer scratch;

  // Hands bytes to the sink, keeping the data-section CRC.
  Status emit(const std::uint8_t* p, std::size_t n, bool crc = true) {
    if (!failure.is_ok()) return failure;
    failure = sink->write(p, n);
    if (!failure.is_ok()) return failure;
    if (crc && opt.crcs) data_crc = crc32_update(data_crc, p, n);
    offset += n;
    return Status::ok();
  }
  Status emit(const ByteBuffer& b) { return emit(b.data(), b.size()); }

  Status emit_record(const Record& r) {
    scratch.clear();
    encode_record(scratch, r);
    return emit(scratch);
  }

  // Records that belong in the data section before messages: into the chunk, or straight out.
  Status put_data_record(const Record& r) {
    encode_record(records, r);
    return maybe_flush();
  }
  Status maybe_flush() { return records.size() >= opt.chunk_size ? flush_records() : Status::ok(); }
  Status flush_records() { return opt.chunked ? close_chunk() : flush_unchunked(); }

  Status flush_unchunked() {
    PIVOT_RETURN_IF_ERROR(emit(records));
    records.clear();
    return Status::ok();
  }

  // Brings records_crc up to the end of the records once `min_pending` bytes are waiting.
  void update_records_crc(std::size_t min_pending) {
    if (!opt.crcs || records.size() - crc_upto < min_pending) return;
    records_crc = crc32_update(records_crc, records.data() + crc_upto, records.size() - crc_upto);
    crc_upto = records.size();
  }

  Status close_chunk();
  Status write_chunk_record(ChunkIndex& index, std::uint32_t crc);
  Status write_message_indexes(ChunkIndex& index);
  Status write_summary();
  void reset_chunk();
};

void McapWriter::State::reset_chunk() {
  records.clear();
  chunk_start_time = std::numeric_limits<std::uint64_t>::max();
  chunk_end_time = 0;
  chunk_has_message = false;
  records_crc = 0;
  crc_upto = 0;
  for (std::uint16_t id : channels_in_chunk) index_by_channel[id - 1].clear();
  channels_in_chunk.clear();
}

Status McapWriter::State::write_chunk_record(ChunkIndex& index, std::uint32_t crc) {
  const bool raw = opt.compression == Compression::kNone;
  if (!raw)
    PIVOT_RETURN_IF_ERROR(compressor->compress({records.data(), records.size()}, compressed));
  const ByteBuffer& body = raw ? records : compressed;
  const std::string_view name = compression_name(opt.compression);

  // Chunk header up to the records' length; the records follow without another copy.
  scratch.clear();
  scratch.put_u8(static_cast<std::uint8_t>(Opcode::kChunk));
  scratch.put_u64(8 + 8 + 8 + 4 + 4 + name.size() + 8 + body.size());
  scratch.put_u64(index.message_start_time);
  scratch.put_u64(index.message_end_time);
  scratch.put_u64(records.size());
  scratch.put_u32(crc);
  scratch.put_string(name);
  scratch.put_u64(body.size());
  index.chunk_start_offset = offset;
  index.chunk_length = scratch.size() + body.size();
  index.compression = name;
  index.compressed_size = body.size();
  index.uncompressed_size = records.size();
  PIVOT_RETURN_IF_ERROR(emit(scratch));
  // Uncompressed records were CRC'd already: combine instead of a second pass over them.
  const bool combine = raw && opt.crcs;
  PIVOT_RETURN_IF_ERROR(emit(body.data(), body.size(), !combine));
  if (combine) data_crc = crc32_combine(data_crc, crc, body.size());
  return Status::ok();
}

Status McapWriter::State::write_message_indexes(ChunkIndex& index) {
  const std::uint64_t start = offset;
  std::sort(channels_in_chunk.begin(), channels_in_chunk.end());
  scratch.clear();
  for (std::uint16_t id : channels_in_chunk) {
    index.message_index_offsets[id] = start + scratch.size();
    const auto& entries = index_by_channel[id - 1];
    scratch.put_u8(static_cast<std::uint8_t>(Opcode::kMessageIndex));
    scratch.put_u64(2 + 4 + entries.size() * 16);
    scratch.put_u16(id);
    scratch.put_u32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& e : entries) scratch.put_u64(e.log_time), scratch.put_u64(e.offset);
  }
  index.message_index_length = scratch.size();
  return emit(scratch);
}

Status McapWriter::State::close_chunk() {
  if (records.size() == 0) return Status::ok();
  ChunkIndex index;
  index.message_start_time = chunk_has_message ? chunk_start_time : 0;
  index.message_end_time = chunk_has_message ? chunk_end_time : 0;
  update_records_crc(0);
  PIVOT_RETURN_IF_ERROR(write_chunk_record(index, records_crc));
  if (opt.message_indexes) PIVOT_RETURN_IF_ERROR(write_message_indexes(index));
  ++stats.chunk_count;
  chunk_indexes.push_back(std::move(index));
  reset_chunk();
  if (opt.on_chunk_written) opt.on_chunk_written(stats.chunk_count, stats.message_count);
  return Status::ok();
}

// Summary groups in a fixed order, each remembered for its SummaryOffset; then the footer.
Status McapWriter::State::write_summary() {
  ByteBuffer summary;
  std::vector<SummaryOffset> groups;
  const std::uint64_t summary_start = offset;
  auto group = [&](Opcode op, auto&& emit_all) {
    const std::size_t begin = summary.size();
    emit_all();
    if (summary.size() > begin) {
      groups.push_back(
          {static_cast<std::uint8_t>(op), summary_start + begin, summary.size() - begin});
    }
  };
  if (opt.repeat_schemas)
    group(Opcode::kSchema, [&] {
      for (auto& s : schemas) encode_record(summary, s);
    });
  if (opt.repeat_channels)
    group(Opcode::kChannel, [&] {
      for (auto& c : channels) encode_record(summary, c);
    });
  if (opt.statistics) group(Opcode::kStatistics, [&] { encode_record(summary, stats); });
  if (opt.chunk_indexes && opt.chunked) {
    group(Opcode::kChunkIndex, [&] {
      for (auto& c : chunk_indexes) encode_record(summary, c);
    });
  }
  if (opt.attachment_indexes) {
    group(Opcode::kAttachmentIndex, [&] {
      for (auto& a : attachment_indexes) encode_record(summary, a);
    });
  }
  if (opt.metadata_indexes) {
    group(Opcode::kMetadataIndex, [&] {
      for (auto& m : metadata_indexes) encode_record(summary, m);
    });
  }
  const bool has_summary = summary.size() > 0;
  const std::uint64_t offsets_start = summary_start + summary.size();
  if (opt.summary_offsets && has_summary)
    for (auto& g : groups) encode_record(summary, g);
  const bool has_offsets = summary_start + summary.size() > offsets_start;

  Footer footer{has_summary ? summary_start : 0, has_offsets ? offsets_start : 0, 0};
  const std::size_t footer_at = summary.size();
  encode_record(summary, footer);
  if (opt.crcs) {
    // The footer's CRC covers the summary and the footer up to (not including) the CRC itself.
    footer.summary_crc = crc32(summary.data(), summary.size() - 4);
    summary.patch_u32(footer_at + kRecordPrefix + 16, footer.summary_crc);
  }
  summary.put_bytes(kMcapMagic, sizeof kMcapMagic);
  return emit(summary.data(), summary.size(), false);
}

// --- McapWriter -------------------------------------------------------------------------------

McapWriter::McapWriter() = default;

McapWriter::~McapWriter() {
  if (is_open()) (void)close();
}

bool McapWriter::is_open() const { return s_ && !s_->closed; }

const Statistics& McapWriter::statistics() const {
  static const Statistics kEmpty;
  return s_ ? s_->stats : kEmpty;
}

std::uint64_t McapWriter::bytes_written() const { return s_ ? s_->offset : 0; }

Status McapWriter::open(const std::string& path, WriterOptions options) {
  auto sink = std::make_unique<FileSink>();
  PIVOT_RETURN_IF_ERROR(sink->open(path));
  Sink& ref = *sink;
  PIVOT_RETURN_IF_ERROR(open(ref, std::move(options)));
  s_->owned_sink = std::move(sink);
  return Status::ok();
}

Status McapWriter::open(Sink& sink, WriterOptions options) {
  if (is_open()) return Status::error("McapWriter::open: already open");
  if (options.chunk_size == 0) return Status::error("WriterOptions.chunk_size must be positive");
  s_ = std::make_unique<State>();
  s_->opt = std::move(options);
  s_->sink = &sink;
  s_->compressor =
      std::make_unique<internal::Compressor>(s_->opt.compression, s_->opt.compression_level);
  s_->records.reserve(s_->opt.chunk_size + (s_->opt.chunk_size >> 2));
  s_->stats.message_start_time = 0;
  PIVOT_RETURN_IF_ERROR(s_->emit(kMcapMagic, sizeof kMcapMagic));
  return s_->emit_record(Header{s_->opt.profile, s_->opt.library});
}

Status McapWriter::add_schema(std::string_view name, std::string_view encoding, ByteView data,
                              std::uint16_t& id) {
  if (!is_open()) return Status::error("add_schema: writer is not open");
  for (const Schema& s : s_->schemas) {
    if (s.name == name && s.encoding == encoding &&
        std::equal(s.data.begin(), s.data.end(), data.begin(), data.end())) {
      id = s.id;
      return Status::ok();
    }
  }
  if (s_->schemas.size() >= 0xFFFF) return Status::error("add_schema: more than 65535 schemas");
  Schema schema{static_cast<std::uint16_t>(s_->schemas.size() + 1), std::string(name),
                std::string(encoding), Bytes(data.begin(), data.end())};
  id = schema.id;
  s_->schemas.push_back(schema);
  ++s_->stats.schema_count;
  return s_->put_data_record(std::move(schema));
}

Status McapWriter::add_channel(std::uint16_t schema_id, std::string_view topic,
                               std::string_view message_encoding, const KeyValueMap& metadata,
                               std::uint16_t& id) {
  if (!is_open()) return Status::error("add_channel: writer is not open");
  if (schema_id > s_->schemas.size()) {
    return Status::error("add_channel \"" + std::string(topic) + "\": unknown schema id " +
                         std::to_string(schema_id));
  }
  if (s_->channel_by_topic.count(topic)) {
    return Status::error("add_channel: topic \"" + std::string(topic) + "\" already has a channel");
  }
  if (s_->channels.size() >= 0xFFFF) return Status::error("add_channel: more than 65535 channels");
  Channel channel{static_cast<std::uint16_t>(s_->channels.size() + 1), schema_id,
                  std::string(topic), std::string(message_encoding), metadata};
  id = channel.id;
  s_->channels.push_back(channel);
  s_->channel_by_topic.emplace(channel.topic, id);
  s_->index_by_channel.emplace_back();
  s_->stats.channel_message_counts[id] = 0;
  ++s_->stats.channel_count;
  return s_->put_data_record(std::move(channel));
}

Status McapWriter::write(const MessageView& m) {
  if (!is_open()) return Status::error("write: writer is not open");
  if (m.channel_id == 0 || m.channel_id > s_->channels.size()) {
    return Status::error("write: unknown channel id " + std::to_string(m.channel_id));
  }
  State& s = *s_;
  // Index entry before encoding: the offset is where this record starts inside the chunk.
  if (s.opt.chunked && s.opt.message_indexes) {
    auto& entries = s.index_by_channel[m.channel_id - 1];
    if (entries.empty()) s.channels_in_chunk.push_back(m.channel_id);
    entries.push_back({m.log_time, s.records.size()});
  }
  internal::encode_message(s.records, m);
  if (s.opt.chunked) s.update_records_crc(16 * 1024);  // CRC while the record is still in L1/L2
  s.chunk_start_time = std::min(s.chunk_start_time, m.log_time);
  s.chunk_end_time = std::max(s.chunk_end_time, m.log_time);
  s.chunk_has_message = true;
  Statistics& st = s.stats;
  st.message_start_time =
      st.message_count ? std::min(st.message_start_time, m.log_time) : m.log_time;
  st.message_end_time = std::max(st.message_end_time, m.log_time);
  ++st.message_count;
  ++st.channel_message_counts[m.channel_id];
  return s.maybe_flush();
}

Status McapWriter::write_attachment(const Attachment& a) {
  if (!is_open()) return Status::error("write_attachment: writer is not open");
  Attachment record = a;
  // The attachment CRC covers every field before it: encode once with crc 0, then CRC the body.
  record.crc = 0;
  ByteBuffer& buf = s_->scratch;
  buf.clear();
  encode_record(buf, record);
  if (s_->opt.crcs) {
    record.crc = crc32(buf.data() + kRecordPrefix, internal::attachment_crc_size(record));
    buf.patch_u32(buf.size() - 4, record.crc);
  }
  AttachmentIndex index{s_->offset,    buf.size(), a.log_time,  a.create_time,
                        a.data.size(), a.name,     a.media_type};
  // Attachments live outside chunks; without chunks, pending messages go first to keep order.
  if (!s_->opt.chunked) {
    ByteBuffer pending = std::move(buf);
    s_->scratch = ByteBuffer();
    PIVOT_RETURN_IF_ERROR(s_->flush_unchunked());
    index.offset = s_->offset;
    PIVOT_RETURN_IF_ERROR(s_->emit(pending));
  } else {
    PIVOT_RETURN_IF_ERROR(s_->emit(buf));
  }
  s_->attachment_indexes.push_back(std::move(index));
  ++s_->stats.attachment_count;
  return Status::ok();
}

Status McapWriter::write_metadata(const Metadata& m) {
  if (!is_open()) return Status::error("write_metadata: writer is not open");
  if (!s_->opt.chunked) PIVOT_RETURN_IF_ERROR(s_->flush_unchunked());
  const std::uint64_t at = s_->offset;
  PIVOT_RETURN_IF_ERROR(s_->emit_record(m));
  s_->metadata_indexes.push_back({at, s_->offset - at, m.name});
  ++s_->stats.metadata_count;
  return Status::ok();
}

Status McapWriter::close() {
  if (!is_open()) return s_ ? s_->failure : Status::error("close: writer was never opened");
  State& s = *s_;
  s.closed = true;
  PIVOT_RETURN_IF_ERROR(s.flush_records());
  PIVOT_RETURN_IF_ERROR(s.emit_record(DataEnd{s.opt.crcs ? s.data_crc : 0}));
  PIVOT_RETURN_IF_ERROR(s.write_summary());
  return s.sink->finish();
}

}  // namespace pivot::logs
