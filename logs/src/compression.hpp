// Chunk compression with zstd and the LZ4 frame format, reusing contexts between chunks.
#pragma once

#include <cstdint>
#include <memory>
#include <string_view>

#include "byte_buffer.hpp"
#include "pivot/logs/mcap_records.hpp"
#include "pivot/logs/status.hpp"

namespace pivot::logs::internal {

// Compresses whole chunks. One per writer; not copyable (owns library contexts).
class Compressor {
 public:
  Compressor(Compression method, int level);
  ~Compressor();
  Compressor(const Compressor&) = delete;
  Compressor& operator=(const Compressor&) = delete;

  // Replaces `out` with the compressed form of `in`.
  Status compress(ByteView in, ByteBuffer& out);
  [[nodiscard]] Compression method() const { return method_; }

 private:
  struct Contexts;
  Compression method_;
  int level_;
  std::unique_ptr<Contexts> ctx_;
};

// Decompresses one chunk's records into `out` (resized to `uncompressed_size`). `compression` is
// the file's string; an unknown one is an error naming it. `offset` is the chunk's, for messages.
Status decompress(std::string_view compression, ByteView in, std::uint64_t uncompressed_size,
                  ByteBuffer& out, std::uint64_t offset);

}  // namespace pivot::logs::internal
