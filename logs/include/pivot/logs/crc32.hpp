// CRC-32 as used by MCAP, zlib, gzip and PNG (CRC-32/ISO-HDLC): reflected
// polynomial 0xEDB88320, initial value 0xFFFFFFFF, final XOR 0xFFFFFFFF.
//
// The entry points dispatch at run time to the fastest kernel the CPU supports:
// on x86-64, an AVX-512 VPCLMULQDQ folding kernel (512-bit registers) or a
// 128-bit PCLMULQDQ folding kernel, otherwise a portable slice-by-16 table
// kernel. All kernels give identical results, so CRCs may be continued across
// kernels and machines.
#pragma once

#include <cstddef>
#include <cstdint>

namespace pivot::logs {

/// Continues a CRC-32 over `size` bytes starting at `data`.
///
/// `crc` is a CRC previously returned by this API (use 0 to start a new one), so
/// `crc32_update(0, a, n) == crc32(a, n)` and
/// `crc32_update(crc32(a, n), b, m) == crc32(a || b)`.
/// `data` may be null only when `size` is 0; then `crc` is returned unchanged.
/// Thread-safe; `data` needs no particular alignment.
[[nodiscard]] std::uint32_t crc32_update(std::uint32_t crc, const void* data,
                                         std::size_t size) noexcept;

/// Returns the CRC-32 of `size` bytes at `data`; the CRC of an empty input is 0.
/// Example: `crc32("123456789", 9) == 0xCBF43926`.
[[nodiscard]] std::uint32_t crc32(const void* data, std::size_t size) noexcept;

/// Returns the CRC-32 of A||B given `crc_a` = crc32(A), `crc_b` = crc32(B) and
/// `size_b` = the length of B in bytes, without touching the data (zlib's
/// crc32_combine semantics). Runs in O(log size_b) time; `size_b == 0` yields
/// `crc_a ^ crc_b`, i.e. `crc_a` when B is empty.
[[nodiscard]] std::uint32_t crc32_combine(std::uint32_t crc_a, std::uint32_t crc_b,
                                          std::uint64_t size_b) noexcept;

/// Kernel selection for crc32_update / crc32.
enum class Crc32Path {
  kAuto,       ///< The fastest kernel this CPU supports.
  kReference,  ///< Portable slice-by-16 table kernel.
  kPclmul,     ///< x86-64 PCLMULQDQ + SSE4.1 folding kernel.
  kVpclmul,    ///< x86-64 AVX-512 (F/BW/VL) + VPCLMULQDQ folding kernel.
};

/// Forces the kernel used by crc32_update / crc32 process-wide (meant for tests
/// and benchmarks). Returns false and changes nothing when `path` is kPclmul and
/// crc32_pclmul_available() is false, when `path` is kVpclmul and
/// crc32_vpclmul_available() is false, or when `path` is not a valid
/// enumerator; returns true otherwise. kAuto picks kVpclmul, then kPclmul, then
/// kReference, whichever is available first. Safe to call concurrently with hashing.
bool set_crc32_path(Crc32Path path) noexcept;

/// Returns the kernel currently in use: kReference, kPclmul or kVpclmul, never kAuto.
[[nodiscard]] Crc32Path active_crc32_path() noexcept;

/// True when this build targets x86-64 and the CPU supports PCLMULQDQ and SSE4.1.
[[nodiscard]] bool crc32_pclmul_available() noexcept;

/// True when this build targets x86-64, the CPU supports AVX-512F, AVX-512BW,
/// AVX-512VL, VPCLMULQDQ, PCLMULQDQ and SSE4.1, and the OS saves the AVX-512
/// register state (XCR0 bits 1-2 and 5-7).
[[nodiscard]] bool crc32_vpclmul_available() noexcept;

namespace internal {

/// Portable slice-by-16 kernel with crc32_update semantics.
std::uint32_t crc32_update_ref(std::uint32_t crc, const void* data, std::size_t size) noexcept;

/// Carry-less-multiply kernel (four 128-bit lanes folded 512 bits at a time) with
/// crc32_update semantics; inputs under 64 bytes and the sub-16-byte tail go
/// through crc32_update_ref. Precondition: crc32_pclmul_available() for inputs
/// of 64 bytes or more. On non-x86-64 builds it is crc32_update_ref.
std::uint32_t crc32_update_pclmul(std::uint32_t crc, const void* data, std::size_t size) noexcept;

/// AVX-512 carry-less-multiply kernel (four 512-bit accumulators folded 2048 bits
/// at a time) with crc32_update semantics; inputs under 256 bytes go through
/// crc32_update_pclmul and the sub-16-byte tail through crc32_update_ref.
/// Precondition: crc32_vpclmul_available() for inputs of 64 bytes or more
/// (which implies crc32_pclmul_available()). On non-x86-64 builds it is
/// crc32_update_ref.
std::uint32_t crc32_update_vpclmul(std::uint32_t crc, const void* data, std::size_t size) noexcept;

/// Constants of the PCLMUL and VPCLMUL kernels, exposed so tests can check their derivation.
/// Each value is a polynomial mod P in the kernel's 33-bit reflected operand
/// layout: bit j holds the coefficient of x^(32 - j) (so a residue r of degree
/// < 32, stored reflected as in a CRC register, appears as r << 1).
struct Crc32FoldConstants {
  std::uint64_t fold2048_lo;  ///< x^(2048+32) mod P: VPCLMUL main loop, low qwords.
  std::uint64_t fold2048_hi;  ///< x^(2048-32) mod P: VPCLMUL main loop, high qwords.
  std::uint64_t fold512_lo;   ///< x^(512+32) mod P: advances a lane's low qword by 512 bits.
  std::uint64_t fold512_hi;   ///< x^(512-32) mod P: advances a lane's high qword by 512 bits.
  std::uint64_t fold384_lo;   ///< x^(384+32) mod P: VPCLMUL 512 -> 128 bit merge, lane 0.
  std::uint64_t fold384_hi;   ///< x^(384-32) mod P.
  std::uint64_t fold256_lo;   ///< x^(256+32) mod P: VPCLMUL 512 -> 128 bit merge, lane 1.
  std::uint64_t fold256_hi;   ///< x^(256-32) mod P.
  std::uint64_t fold128_lo;   ///< x^(128+32) mod P: advances the low qword by 128 bits.
  std::uint64_t fold128_hi;   ///< x^(128-32) mod P: advances the high qword by 128 bits.
  std::uint64_t reduce96;     ///< x^96 mod P: first step of the 128 -> 32 bit reduction.
  std::uint64_t reduce64;     ///< x^64 mod P: second step of the reduction.
  std::uint64_t barrett_mu;   ///< floor(x^64 / P), degree 32: Barrett quotient estimate.
  std::uint64_t poly;         ///< P itself, degree 32.
};

/// Returns the constants the PCLMUL and VPCLMUL kernels use (available on every build).
[[nodiscard]] Crc32FoldConstants crc32_fold_constants() noexcept;

}  // namespace internal
}  // namespace pivot::logs
