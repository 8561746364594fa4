#include "compression.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <cstring>
#include <string>

namespace pivot::logs::internal {

struct Compressor::Contexts {
  ZSTD_CCtx* zstd = nullptr;
  LZ4F_cctx* lz4 = nullptr;
  ~Contexts() {
    if (zstd) ZSTD_freeCCtx(zstd);
    if (lz4) LZ4F_freeCompressionContext(lz4);
  }
};

Compressor::Compressor(Compression method, int level)
    : method_(method), level_(level), ctx_(std::make_unique<Contexts>()) {
  if (method == Compression::kZstd) ctx_->zstd = ZSTD_createCCtx();
  if (method == Compression::kLz4) LZ4F_createCompressionContext(&ctx_->lz4, LZ4F_VERSION);
}

Compressor::~Compressor() = default;

Status Compressor::compress(ByteView in, ByteBuffer& out) {
  switch (method_) {
    case Compression::kNone:
      out.clear();
      out.put_bytes(in.data(), in.size());
      return Status::ok();
    case Compression::kZstd: {
      out.resize(ZSTD_compressBound(in.size()));
      const std::size_t n = ZSTD_compressCCtx(ctx_->zstd, out.data(), out.size(), in.data(),
                                              in.size(), level_ ? level_ : 1);
      if (ZSTD_isError(n)) return Status::error(std::string("zstd: ") + ZSTD_getErrorName(n));
      out.resize(n);
      return Status::ok();
    }
    case Compression::kLz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = in.size();
      prefs.frameInfo.blockSizeID = LZ4F_max4MB;
      prefs.compressionLevel = level_;
      out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
      // Begin, one update over the whole chunk, end: the frame API with a reused context.
      std::size_t n = LZ4F_compressBegin(ctx_->lz4, out.data(), out.size(), &prefs);
      if (LZ4F_isError(n)) return Status::error(std::string("lz4: ") + LZ4F_getErrorName(n));
      std::size_t used = n;
      n = LZ4F_compressUpdate(ctx_->lz4, out.data() + used, out.size() - used, in.data(), in.size(),
                              nullptr);
      if (LZ4F_isError(n)) return Status::error(std::string("lz4: ") + LZ4F_getErrorName(n));
      used += n;
      n = LZ4F_compressEnd(ctx_->lz4, out.data() + used, out.size() - used, nullptr);
      if (LZ4F_isError(n)) return Status::error(std::string("lz4: ") + LZ4F_getErrorName(n));
      n += used;
      if (LZ4F_isError(n)) return Status::error(std::string("lz4: ") + LZ4F_getErrorName(n));
      out.resize(n);
      return Status::ok();
    }
  }
  return Status::error("unknown compression");
}

namespace {

std::string at(std::uint64_t offset) { return " in chunk at byte " + std::to_string(offset); }

Status decompress_zstd(ByteView in, std::uint64_t size, ByteBuffer& out, std::uint64_t offset) {
  // Reused across calls on this thread: the context is large and its set-up shows in profiles.
  thread_local std::unique_ptr<ZSTD_DCtx, std::size_t (*)(ZSTD_DCtx*)> dctx(ZSTD_createDCtx(),
                                                                            ZSTD_freeDCtx);
  const std::size_t n = ZSTD_decompressDCtx(dctx.get(), out.data(), size, in.data(), in.size());
  if (ZSTD_isError(n)) {
    return Status::error(std::string("zstd decompression failed") + at(offset) + ": " +
                         ZSTD_getErrorName(n));
  }
  if (n != size) {
    return Status::error("zstd data decompresses to " + std::to_string(n) +
                         " bytes but the chunk says " + std::to_string(size) + at(offset));
  }
  return Status::ok();
}

Status decompress_lz4(ByteView in, std::uint64_t size, ByteBuffer& out, std::uint64_t offset) {
  // One context per thread: it owns block buffers (up to 8 MiB) that must not be re-made per chunk.
  thread_local std::unique_ptr<LZ4F_dctx, LZ4F_errorCode_t (*)(LZ4F_dctx*)> dctx(
      nullptr, LZ4F_freeDecompressionContext);
  if (!dctx) {
    LZ4F_dctx* raw = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) {
      return Status::error("lz4: cannot create a decompression context");
    }
    dctx.reset(raw);
  }
  LZ4F_resetDecompressionContext(dctx.get());
  std::size_t src_used = 0, dst_used = 0, hint = 1;
  // Feed until the frame ends (hint 0), the input runs out or the output is full.
  while (hint != 0 && src_used < in.size()) {
    std::size_t dst_n = size - dst_used, src_n = in.size() - src_used;
    hint = LZ4F_decompress(dctx.get(), out.data() + dst_used, &dst_n, in.data() + src_used, &src_n,
                           nullptr);
    if (LZ4F_isError(hint)) {
      return Status::error(std::string("lz4 decompression failed") + at(offset) + ": " +
                           LZ4F_getErrorName(hint));
    }
    src_used += src_n;
    dst_used += dst_n;
    if (src_n == 0 && dst_n == 0) break;
  }
  if (hint != 0) return Status::error("lz4 frame is truncated" + at(offset));
  if (dst_used != size) {
    return Status::error("lz4 data decompresses to " + std::to_string(dst_used) +
                         " bytes but the chunk says " + std::to_string(size) + at(offset));
  }
  return Status::ok();
}

}  // namespace

Status decompress(std::string_view compression, ByteView in, std::uint64_t uncompressed_size,
                  ByteBuffer& out, std::uint64_t offset) {
  if (compression.empty()) {
    if (in.size() != uncompressed_size) {
      return Status::error("uncompressed chunk holds " + std::to_string(in.size()) +
                           " bytes but says " + std::to_string(uncompressed_size) + at(offset));
    }
    out.clear();
    out.put_bytes(in.data(), in.size());
    return Status::ok();
  }
  if (compression != "zstd" && compression != "lz4") {
    return Status::error("unknown compression \"" + std::string(compression) + "\"" + at(offset));
  }
  out.resize(uncompressed_size);
  if (compression == "zstd") return decompress_zstd(in, uncompressed_size, out, offset);
  return decompress_lz4(in, uncompressed_size, out, offset);
}

}  // namespace pivot::logs::internal
