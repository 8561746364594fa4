// A growable byte buffer that does not zero what it reserves, and little-endian field encoders.
#pragma once

#include <bit>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <string_view>

namespace pivot::logs::internal {

// Owns its storage; movable, not copyable (buffers are large and copies would be accidental).
class ByteBuffer {
 public:
  ByteBuffer() = default;
  ByteBuffer(const ByteBuffer&) = delete;
  ByteBuffer& operator=(const ByteBuffer&) = delete;
  ByteBuffer(ByteBuffer&&) noexcept = default;
  ByteBuffer& operator=(ByteBuffer&&) noexcept = default;

  [[nodiscard]] std::uint8_t* data() { return data_.get(); }
  [[nodiscard]] const std::uint8_t* data() const { return data_.get(); }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] std::size_t capacity() const { return capacity_; }
  void clear() { size_ = 0; }

  void reserve(std::size_t n) {
    if (n <= capacity_) return;
    // Callers bound sizes read from files; this keeps the doubling below from wrapping.
    if (n > (SIZE_MAX >> 2)) throw std::length_error("ByteBuffer: " + std::to_string(n) + " bytes");
    std::size_t grown = capacity_ ? capacity_ : 256;
    while (grown < n) grown *= 2;
    std::unique_ptr<std::uint8_t[]> fresh(new std::uint8_t[grown]);
    if (size_) std::memcpy(fresh.get(), data_.get(), size_);
    data_ = std::move(fresh);
    capacity_ = grown;
  }
  // Grows by n bytes (left uninitialised) and returns where they start.
  std::uint8_t* extend(std::size_t n) {
    reserve(size_ + n);
    std::uint8_t* at = data_.get() + size_;
    size_ += n;
    return at;
  }
  void resize(std::size_t n) {
    reserve(n);
    size_ = n;
  }

  void put_bytes(const void* p, std::size_t n) {
    if (n) std::memcpy(extend(n), p, n);
  }
  void put_u8(std::uint8_t v) { *extend(1) = v; }
  void put_u16(std::uint16_t v) { put_le(v); }
  void put_u32(std::uint32_t v) { put_le(v); }
  void put_u64(std::uint64_t v) { put_le(v); }
  void put_string(std::string_view s) {
    put_u32(static_cast<std::uint32_t>(s.size()));
    put_bytes(s.data(), s.size());
  }
  // Overwrites a u64 already written at `at` (for lengths known only after the content).
  void patch_u64(std::size_t at, std::uint64_t v) { store_le(data_.get() + at, v); }
  void patch_u32(std::size_t at, std::uint32_t v) { store_le(data_.get() + at, v); }

  template <typename T>
  static void store_le(std::uint8_t* p, T v) {
    static_assert(std::endian::native == std::endian::little, "pivot assumes a little-endian host");
    std::memcpy(p, &v, sizeof v);
  }

 private:
  template <typename T>
  void put_le(T v) {
    store_le(extend(sizeof v), v);
  }

  std::unique_ptr<std::uint8_t[]> data_;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
};

}  // namespace pivot::logs::internal
