// SHA-256 (FIPS 180-4), for the content hash of the files a run used (the model in pivot.RunInfo).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "pivot/logs/status.hpp"

namespace pivot::logs {

// Incremental SHA-256. Copyable (the state is a few words).
class Sha256 {
 public:
  Sha256();
  // Adds `size` bytes at `data` (null only when size is 0).
  void update(const void* data, std::size_t size);
  // The digest of everything added; the object is reset afterwards.
  [[nodiscard]] std::array<std::uint8_t, 32> finish();

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t bytes_ = 0;
};

// 64 lowercase hex digits of `digest`.
[[nodiscard]] std::string to_hex(const std::array<std::uint8_t, 32>& digest);

// The SHA-256 of the file at `path` in hex. Errors: a file that cannot be opened or read.
Status sha256_file(const std::string& path, std::string& hex);

}  // namespace pivot::logs
