// MCAP write and read throughput for uncompressed, lz4 and zstd chunks, beside raw memcpy and raw
// lz4/zstd on the same bytes, in one run. Medians of repeated trials; see docs/benchmarks.md.
//
//   bench_mcap [--mib N] [--trials K] [--message-bytes B]
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "byte_buffer.hpp"
#include "mcap_codec.hpp"
#include "pivot/logs/crc32.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_writer.hpp"

namespace {

using namespace pivot::logs;
using Clock = std::chrono::steady_clock;

// A sink into memory reserved up front, so the writer is timed, not vector growth.
class PreallocatedSink final : public Sink {
 public:
  explicit PreallocatedSink(std::size_t capacity)
      : buf_(new std::uint8_t[capacity]), cap_(capacity) {
    std::memset(buf_.get(), 0, cap_);  // fault the pages in before timing
  }
  Status write(const std::uint8_t* p, std::size_t n) override {
    if (size_ + n > cap_) return Status::error("bench sink full");
    std::memcpy(buf_.get() + size_, p, n);
    size_ += n;
    return Status::ok();
  }
  Status finish() override { return Status::ok(); }
  void reset() { size_ = 0; }
  [[nodiscard]] ByteView bytes() const { return {buf_.get(), size_}; }

 private:
  std::unique_ptr<std::uint8_t[]> buf_;
  std::size_t cap_, size_ = 0;
};

// Point clouds as a depth camera gives them: a 1 mm-quantised depth image of a shelf floor and a
// box, deprojected through a pinhole to float32 xyz, cut into messages of `each` bytes. Small
// messages (`each` < 1 KiB) instead look like logged poses: a few doubles and a frame name.
std::vector<Bytes> make_payloads(std::size_t total, std::size_t each) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.0015);
  std::vector<Bytes> out;
  std::vector<float> xyz;
  int u = 0, v = 0;
  const double fx = 380, fy = 380, cx = 320, cy = 240;
  while (out.size() * each < total) {
    Bytes b(each);
    if (each < 1024) {
      for (std::size_t k = 0; k + 8 <= each; k += 8) {
        const double d = 0.1 * static_cast<double>(out.size() % 100) + noise(rng);
        std::memcpy(b.data() + k, &d, 8);
      }
      std::memcpy(b.data(), "object/pose", 11);
    } else {
      xyz.clear();
      while (xyz.size() * 4 + 12 <= each) {
        const bool on_box = u > 250 && u < 400 && v > 200 && v < 300;
        const double depth = std::round(((on_box ? 0.55 : 0.62) + noise(rng)) * 1000.0) / 1000.0;
        xyz.push_back(static_cast<float>((u - cx) * depth / fx));
        xyz.push_back(static_cast<float>((v - cy) * depth / fy));
        xyz.push_back(static_cast<float>(depth));
        if (++u == 640) u = 0, v = (v + 1) % 480;
      }
      std::memcpy(b.data(), xyz.data(), xyz.size() * 4);
    }
    out.push_back(std::move(b));
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Median seconds of `trials` runs of `fn`.
double time_it(int trials, const std::function<void()>& fn) {
  std::vector<double> s;
  for (int t = 0; t < trials; ++t) {
    const auto a = Clock::now();
    fn();
    s.push_back(std::chrono::duration<double>(Clock::now() - a).count());
  }
  return median(s);
}

// The chunks' record bytes exactly as the writer lays them out, for the raw baselines.
std::vector<Bytes> chunk_records(const std::vector<Bytes>& payloads, std::size_t chunk_size) {
  std::vector<Bytes> chunks;
  internal::ByteBuffer buf;
  std::uint32_t seq = 0;
  for (const Bytes& p : payloads) {
    internal::encode_message(buf, {1, seq, 1000ull * seq, 1000ull * seq, p});
    ++seq;
    if (buf.size() >= chunk_size) {
      chunks.emplace_back(buf.data(), buf.data() + buf.size());
      buf.clear();
    }
  }
  if (buf.size()) chunks.emplace_back(buf.data(), buf.data() + buf.size());
  return chunks;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

struct Row {
  std::string what;
  double seconds;
  std::size_t bytes;
};

void print_row(const Row& r, double baseline_s) {
  const double mbs = static_cast<double>(r.bytes) / r.seconds / 1e6;
  if (baseline_s > 0) {
    std::printf("  %-34s %9.0f MB/s   %5.1f%% of baseline\n", r.what.c_str(), mbs,
                100.0 * baseline_s / r.seconds);
  } else {
    std::printf("  %-34s %9.0f MB/s   (baseline)\n", r.what.c_str(), mbs);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t mib = 128, message_bytes = 64 * 1024;
  int trials = 7;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--mib")
      mib = std::strtoull(argv[i + 1], nullptr, 10);
    else if (a == "--trials")
      trials = std::atoi(argv[i + 1]);
    else if (a == "--message-bytes")
      message_bytes = std::strtoull(argv[i + 1], nullptr, 10);
    else
      return std::fprintf(stderr, "bench_mcap: unknown option %s\n", a.c_str()), 2;
  }
  const std::size_t chunk_size = 1 << 20;
  const auto payloads = make_payloads(mib << 20, message_bytes);
  std::size_t total = 0;
  for (const auto& p : payloads) total += p.size();
  std::printf(
      "bench_mcap: %zu messages of %zu bytes (%.0f MiB), chunks of %zu KiB, median of %d trials\n",
      payloads.size(), message_bytes, static_cast<double>(total) / (1 << 20), chunk_size >> 10,
      trials);
  std::printf("cpu: %s; crc32 kernel: %s\n", cpu_model().c_str(),
              active_crc32_path() == Crc32Path::kVpclmul  ? "vpclmul (AVX-512)"
              : active_crc32_path() == Crc32Path::kPclmul ? "pclmul"
                                                          : "reference");

  // Raw baselines on the same bytes.
  std::unique_ptr<std::uint8_t[]> dst(new std::uint8_t[total + (64 << 20)]);
  std::memset(dst.get(), 0, total);
  const double memcpy_s = time_it(trials, [&] {
    std::size_t off = 0;
    for (const auto& p : payloads)
      std::memcpy(dst.get() + off, p.data(), p.size()), off += p.size();
  });
  const auto chunks = chunk_records(payloads, chunk_size);
  std::vector<Bytes> lz4_out(chunks.size()), zstd_out(chunks.size());
  ZSTD_CCtx* zc = ZSTD_createCCtx();
  LZ4F_cctx* lc = nullptr;
  LZ4F_createCompressionContext(&lc, LZ4F_VERSION);
  LZ4F_preferences_t prefs{};
  prefs.frameInfo.blockSizeID = LZ4F_max4MB;
  const double lz4_s = time_it(trials, [&] {
    for (std::size_t i = 0; i < chunks.size(); ++i) {
      lz4_out[i].resize(LZ4F_compressFrameBound(chunks[i].size(), &prefs));
      std::size_t n = LZ4F_compressBegin(lc, lz4_out[i].data(), lz4_out[i].size(), &prefs);
      n += LZ4F_compressUpdate(lc, lz4_out[i].data() + n, lz4_out[i].size() - n, chunks[i].data(),
                               chunks[i].size(), nullptr);
      n += LZ4F_compressEnd(lc, lz4_out[i].data() + n, lz4_out[i].size() - n, nullptr);
      lz4_out[i].resize(n);
    }
  });
  const double zstd_s = time_it(trials, [&] {
    for (std::size_t i = 0; i < chunks.size(); ++i) {
      zstd_out[i].resize(ZSTD_compressBound(chunks[i].size()));
      zstd_out[i].resize(ZSTD_compressCCtx(zc, zstd_out[i].data(), zstd_out[i].size(),
                                           chunks[i].data(), chunks[i].size(), 1));
    }
  });
  ZSTD_DCtx* zd = ZSTD_createDCtx();
  LZ4F_dctx* ld = nullptr;
  LZ4F_createDecompressionContext(&ld, LZ4F_VERSION);
  const double unlz4_s = time_it(trials, [&] {
    for (std::size_t i = 0; i < chunks.size(); ++i) {
      std::size_t dn = chunks[i].size(), sn = lz4_out[i].size();
      LZ4F_resetDecompressionContext(ld);
      LZ4F_decompress(ld, dst.get(), &dn, lz4_out[i].data(), &sn, nullptr);
    }
  });
  const double unzstd_s = time_it(trials, [&] {
    for (std::size_t i = 0; i < chunks.size(); ++i) {
      ZSTD_decompressDCtx(zd, dst.get(), chunks[i].size(), zstd_out[i].data(), zstd_out[i].size());
    }
  });

  PreallocatedSink sink(total + (total >> 2) + (16 << 20));
  std::printf("\nwrite (payload bytes per second)\n");
  print_row({"memcpy", memcpy_s, total}, 0);
  for (Compression c : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    const double w_s = time_it(trials, [&] {
      sink.reset();
      McapWriter w;
      WriterOptions o;
      o.compression = c;
      o.chunk_size = chunk_size;
      o.crcs = std::getenv("BENCH_NO_CRC") == nullptr;
      (void)w.open(sink, o);
      std::uint16_t ch = 0;
      (void)w.add_channel(0, "/cloud", "x-bench", {}, ch);
      std::uint32_t seq = 0;
      for (const auto& p : payloads)
        (void)w.write({ch, seq, 1000ull * seq, 1000ull * seq, p}), ++seq;
      if (!w.close().is_ok()) std::abort();
    });
    const double base = c == Compression::kNone  ? memcpy_s
                        : c == Compression::kLz4 ? lz4_s
                                                 : zstd_s;
    const std::string name =
        std::string("mcap writer, ") +
        (c == Compression::kNone ? "uncompressed" : std::string(compression_name(c)));
    if (c != Compression::kNone)
      print_row(
          {std::string("raw ") + std::string(compression_name(c)) + " (same chunks)", base, total},
          0);
    print_row({name, w_s, total}, base);
    std::printf("  %-34s %9.2f (file %zu bytes)\n", "  compression ratio",
                static_cast<double>(total) / static_cast<double>(sink.bytes().size()),
                sink.bytes().size());

    // Read back what was just written: indexed, all messages in log-time order.
    const Bytes file(sink.bytes().begin(), sink.bytes().end());
    MemorySource src(file);
    std::size_t seen = 0;
    const double r_s = time_it(trials, [&] {
      McapReader r;
      if (!r.open(src).is_ok()) std::abort();
      seen = 0;
      (void)r.read_messages(
          {}, [&](const MessageEvent& e) { return seen += e.message.data.size(), true; });
    });
    const double rbase = c == Compression::kNone  ? memcpy_s
                         : c == Compression::kLz4 ? unlz4_s
                                                  : unzstd_s;
    if (c != Compression::kNone)
      print_row(
          {std::string("raw ") + std::string(compression_name(c)) + " decompress", rbase, total},
          0);
    print_row({"mcap indexed reader" + std::string(seen == total ? "" : " (MISMATCH)"), r_s, total},
              rbase);
    std::printf("\n");
  }
  ZSTD_freeCCtx(zc), ZSTD_freeDCtx(zd), LZ4F_freeCompressionContext(lc),
      LZ4F_freeDecompressionContext(ld);

  // CRC-32 kernels on 1 MiB pieces of the same payload bytes.
  std::printf("crc32 (1 MiB buffers)\n");
  const std::pair<Crc32Path, const char*> paths[] = {
      {Crc32Path::kReference, "reference slice-by-16"},
      {Crc32Path::kPclmul, "pclmul"},
      {Crc32Path::kVpclmul, "vpclmul (AVX-512)"}};
  double ref_s = 0;
  for (const auto& [path, name] : paths) {
    if (!set_crc32_path(path)) {
      std::printf("  %-34s not available on this CPU\n", name);
      continue;
    }
    volatile std::uint32_t sink_crc = 0;
    const double s = time_it(trials, [&] {
      for (const auto& c : chunks) sink_crc = crc32(c.data(), c.size());
    });
    print_row({name, s, total}, ref_s);
    if (ref_s == 0) ref_s = s;
  }
  (void)set_crc32_path(Crc32Path::kAuto);
  return 0;
}
