// CRC-32/ISO-HDLC kernels and run-time dispatch; see crc32.hpp for semantics.
//
// Notation: P is the generator polynomial of degree 32. The "raw register" is
// the bitwise complement of a public CRC value; bit i holds the coefficient of
// x^(31-i) (the reflected convention), so the first message byte lands in the
// low bits. Starting from register S, a message M of n bytes leaves
// (S(x) * x^(8n) + M(x) * x^32) mod P: S acts as if XORed onto M's first 32 bits.
#include "pivot/logs/crc32.hpp"

#include <array>
#include <atomic>
#include <bit>
#include <cstring>

#if defined(__x86_64__)
#include <cpuid.h>
#include <immintrin.h>
#define PIVOT_CRC32_HAVE_PCLMUL 1
// Only the vector kernels are built for PCLMULQDQ/SSE4.1 and AVX-512/VPCLMULQDQ;
// everything else stays baseline x86-64.
#define PIVOT_CRC32_PCLMUL_TARGET __attribute__((target("pclmul,sse4.1")))
#define PIVOT_CRC32_VPCLMUL_TARGET \
  __attribute__((target("avx512f,avx512bw,avx512vl,vpclmulqdq,pclmul,sse4.1")))
#else
#define PIVOT_CRC32_HAVE_PCLMUL 0
#endif

namespace pivot::logs {
namespace {

// ---------------------------------------------------------------------------
// GF(2) arithmetic modulo P on reflected 32-bit residues.
// ---------------------------------------------------------------------------

// P without its x^32 term, reflected: bit i holds the coefficient of x^(31-i).
constexpr std::uint32_t kPolyReflected = 0xEDB88320u;
// The residue 1 (x^0) in the reflected layout.
constexpr std::uint32_t kOne = 1u << 31;

// Multiplies a reflected residue by x mod P: one step of the CRC shift register.
constexpr std::uint32_t mul_x(std::uint32_t v) noexcept {
  return (v >> 1) ^ ((v & 1u) != 0 ? kPolyReflected : 0u);
}

// Multiplies two reflected residues mod P by shift-and-add.
constexpr std::uint32_t mul_mod(std::uint32_t a, std::uint32_t b) noexcept {
  std::uint32_t product = 0;
  // Walk a's coefficients from x^0 upward while b tracks b * x^k mod P; stop when a is used up.
  for (std::uint32_t bit = kOne; a != 0; bit >>= 1) {
    if ((a & bit) != 0) {
      product ^= b;
      a ^= bit;
    }
    b = mul_x(b);
  }
  return product;
}

// x^(2^k) mod P for k < 67, enough for exponents 8 * n with any 64-bit n.
constexpr std::size_t kPow2Count = 67;
constexpr std::array<std::uint32_t, kPow2Count> make_pow2_table() noexcept {
  std::array<std::uint32_t, kPow2Count> table{};
  // Repeated squaring: x^(2^(k+1)) = (x^(2^k))^2.
  table[0] = kOne >> 1;  // x^1
  for (std::size_t k = 1; k < kPow2Count; ++k) table[k] = mul_mod(table[k - 1], table[k - 1]);
  return table;
}
constexpr auto kPow2 = make_pow2_table();

// Returns x^(e * 2^shift) mod P in O(log e) multiplications.
constexpr std::uint32_t x_pow(std::uint64_t e, std::size_t shift = 0) noexcept {
  std::uint32_t result = kOne;
  // Square-and-multiply over the binary digits of e, using the precomputed squares.
  for (std::size_t k = shift; e != 0; e >>= 1, ++k) {
    if ((e & 1u) != 0) result = mul_mod(result, kPow2[k]);
  }
  return result;
}

// ---------------------------------------------------------------------------
// PCLMUL constants, derived at compile time (see Crc32FoldConstants).
// ---------------------------------------------------------------------------

// x^e mod P in the 33-bit reflected operand layout (bit j holds x^(32-j)).
constexpr std::uint64_t fold_constant(std::uint64_t e) noexcept {
  return std::uint64_t{x_pow(e)} << 1;
}

// Reverses the low 33 bits: converts between normal (bit i = x^i) and the 33-bit reflected layout.
constexpr std::uint64_t reflect33(std::uint64_t v) noexcept {
  std::uint64_t out = 0;
  for (int i = 0; i <= 32; ++i) out |= ((v >> i) & 1u) << (32 - i);
  return out;
}

// P including x^32, in the 33-bit reflected layout.
constexpr std::uint64_t kPoly33 = (std::uint64_t{kPolyReflected} << 1) | 1u;

// floor(x^64 / P) by long division in normal form, returned in the 33-bit reflected layout.
constexpr std::uint64_t barrett_mu() noexcept {
  const std::uint64_t poly_normal = reflect33(kPoly33);
  std::uint64_t remainder = 0;
  std::uint64_t quotient = 0;
  // Bring down x^64 one coefficient at a time, subtracting P whenever degree 32 appears.
  for (int i = 64; i >= 0; --i) {
    remainder = (remainder << 1) | (i == 64 ? 1u : 0u);
    if ((remainder >> 32) != 0) {
      remainder ^= poly_normal;
      quotient |= std::uint64_t{1} << i;
    }
  }
  return reflect33(quotient);
}

constexpr internal::Crc32FoldConstants kFold{
    .fold2048_lo = fold_constant(2048 + 32),
    .fold2048_hi = fold_constant(2048 - 32),
    .fold512_lo = fold_constant(512 + 32),
    .fold512_hi = fold_constant(512 - 32),
    .fold384_lo = fold_constant(384 + 32),
    .fold384_hi = fold_constant(384 - 32),
    .fold256_lo = fold_constant(256 + 32),
    .fold256_hi = fold_constant(256 - 32),
    .fold128_lo = fold_constant(128 + 32),
    .fold128_hi = fold_constant(128 - 32),
    .reduce96 = fold_constant(96),
    .reduce64 = fold_constant(64),
    .barrett_mu = barrett_mu(),
    .poly = kPoly33,
};

// ---------------------------------------------------------------------------
// Portable slice-by-16 kernel.
// ---------------------------------------------------------------------------

constexpr std::size_t kSlices = 16;
using SliceTables = std::array<std::array<std::uint32_t, 256>, kSlices>;

constexpr SliceTables make_slice_tables() noexcept {
  SliceTables t{};
  // Table 0 is the classic byte table: the register contribution of one byte.
  for (std::uint32_t b = 0; b < 256; ++b) {
    std::uint32_t c = b;
    for (int bit = 0; bit < 8; ++bit) c = mul_x(c);
    t[0][b] = c;
  }
  // Table k is table k-1 advanced by one zero byte, so one lookup covers a byte k positions back.
  for (std::size_t k = 1; k < kSlices; ++k) {
    for (std::size_t b = 0; b < 256; ++b) t[k][b] = (t[k - 1][b] >> 8) ^ t[0][t[k - 1][b] & 0xFFu];
  }
  return t;
}
constexpr SliceTables kTables = make_slice_tables();

// Loads 4 bytes as a little-endian word, matching the reflected register's byte order.
inline std::uint32_t load_le32(const unsigned char* p) noexcept {
  std::uint32_t v = 0;
  std::memcpy(&v, p, sizeof v);
  // Big-endian hosts need the bytes swapped so byte 0 meets the register's low bits.
  if constexpr (std::endian::native == std::endian::big) {
    v = ((v & 0x000000FFu) << 24) | ((v & 0x0000FF00u) << 8) | ((v & 0x00FF0000u) >> 8) | (v >> 24);
  }
  return v;
}

// Looks up the four bytes of w; byte j sits (base + 3 - j) bytes before the end of the block.
inline std::uint32_t lookup4(std::uint32_t w, std::size_t base) noexcept {
  return kTables[base + 3][w & 0xFFu] ^ kTables[base + 2][(w >> 8) & 0xFFu] ^
         kTables[base + 1][(w >> 16) & 0xFFu] ^ kTables[base][w >> 24];
}

// Advances the raw register over 16 bytes with 16 independent lookups.
inline std::uint32_t step16(std::uint32_t reg, const unsigned char* p) noexcept {
  return lookup4(load_le32(p) ^ reg, 12) ^ lookup4(load_le32(p + 4), 8) ^
         lookup4(load_le32(p + 8), 4) ^ lookup4(load_le32(p + 12), 0);
}

// Advances the raw register over n bytes.
std::uint32_t update_raw_ref(std::uint32_t reg, const unsigned char* p, std::size_t n) noexcept {
  // Bulk: 16 bytes per step keeps the dependency chain short.
  for (; n >= 16; n -= 16, p += 16) reg = step16(reg, p);
  // Tail: classic one-byte table step.
  for (; n > 0; --n, ++p) reg = (reg >> 8) ^ kTables[0][(reg ^ *p) & 0xFFu];
  return reg;
}

// ---------------------------------------------------------------------------
// PCLMULQDQ folding kernel (x86-64 only).
//
// A 128-bit lane loaded from memory holds a polynomial R of degree < 128 with
// bit k <-> x^(127-k): its low qword H carries x^127..x^64 and its high qword
// L carries x^63..x^0, i.e. R = H*x^64 + L. A carry-less product of a qword
// (bit i <-> x^(63-i)) and a 33-bit-layout constant (bit j <-> x^(32-j)) has
// bit k <-> x^(95-k); read as a lane that is the product times x^32, hence the
// "+-32" in the folding exponents.
// ---------------------------------------------------------------------------

#if PIVOT_CRC32_HAVE_PCLMUL

// Inputs shorter than this go to the table kernel: four lanes must be filled at least once.
constexpr std::size_t kPclmulMinSize = 64;

PIVOT_CRC32_PCLMUL_TARGET inline __m128i load128(const unsigned char* p) noexcept {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}

// Packs two constants: `lo` multiplies a lane's low qword, `hi` its high qword.
PIVOT_CRC32_PCLMUL_TARGET inline __m128i pack(std::uint64_t lo, std::uint64_t hi) noexcept {
  return _mm_set_epi64x(static_cast<long long>(hi), static_cast<long long>(lo));
}

// Returns a 128-bit value congruent to lane * x^D mod P, for the distance D baked into k.
PIVOT_CRC32_PCLMUL_TARGET inline __m128i fold(__m128i lane, __m128i k) noexcept {
  return _mm_xor_si128(_mm_clmulepi64_si128(lane, k, 0x00), _mm_clmulepi64_si128(lane, k, 0x11));
}

// Reduces a lane R to the raw register R * x^32 mod P.
PIVOT_CRC32_PCLMUL_TARGET inline std::uint32_t reduce128(__m128i r) noexcept {
  const __m128i k = pack(kFold.reduce96, kFold.reduce64);
  const __m128i barrett = pack(kFold.barrett_mu, kFold.poly);
  const __m128i low32 = _mm_set_epi32(0, 0, 0, -1);
  // R*x^32 = H*x^96 + L*x^32: replace x^96 by its residue, leaving U (bit k <-> x^(95-k)).
  const __m128i u = _mm_xor_si128(_mm_clmulepi64_si128(r, k, 0x00), _mm_srli_si128(r, 8));
  // U = U1*x^64 + U0 with U1 in the low dword: fold U1 by x^64 mod P, leaving V of degree < 64.
  const __m128i v =
      _mm_xor_si128(_mm_clmulepi64_si128(_mm_and_si128(u, low32), k, 0x10), _mm_srli_si128(u, 4));
  // Barrett: q = floor(V1 * mu / x^32) lands in the low dword; V - q*P leaves V mod P in dword 1.
  const __m128i q = _mm_clmulepi64_si128(_mm_and_si128(v, low32), barrett, 0x00);
  const __m128i qp = _mm_clmulepi64_si128(_mm_and_si128(q, low32), barrett, 0x10);
  return static_cast<std::uint32_t>(_mm_extract_epi32(_mm_xor_si128(v, qp), 1));
}

// Advances the raw register over n bytes; requires n >= 64 and n % 16 == 0.
PIVOT_CRC32_PCLMUL_TARGET std::uint32_t update_raw_pclmul(std::uint32_t reg, const unsigned char* p,
                                                          std::size_t n) noexcept {
  // The incoming register is XORed onto the first 32 message bits (see the file comment).
  __m128i x0 = _mm_xor_si128(load128(p), _mm_cvtsi32_si128(static_cast<int>(reg)));
  __m128i x1 = load128(p + 16);
  __m128i x2 = load128(p + 32);
  __m128i x3 = load128(p + 48);
  p += 64;
  n -= 64;
  // Main loop: four independent lanes, each moved 512 bits on, hide the multiplier latency.
  const __m128i k512 = pack(kFold.fold512_lo, kFold.fold512_hi);
  for (; n >= 64; n -= 64, p += 64) {
    x0 = _mm_xor_si128(fold(x0, k512), load128(p));
    x1 = _mm_xor_si128(fold(x1, k512), load128(p + 16));
    x2 = _mm_xor_si128(fold(x2, k512), load128(p + 32));
    x3 = _mm_xor_si128(fold(x3, k512), load128(p + 48));
  }
  // Merge the lanes: each one is 128 bits ahead of the next.
  const __m128i k128 = pack(kFold.fold128_lo, kFold.fold128_hi);
  __m128i r = _mm_xor_si128(fold(x0, k128), x1);
  r = _mm_xor_si128(fold(r, k128), x2);
  r = _mm_xor_si128(fold(r, k128), x3);
  // Remaining whole 16-byte blocks, one lane at a time.
  for (; n >= 16; n -= 16, p += 16) r = _mm_xor_si128(fold(r, k128), load128(p));
  return reduce128(r);
}

// ---------------------------------------------------------------------------
// AVX-512 VPCLMULQDQ folding kernel (x86-64 only).
//
// A 512-bit register holds four consecutive 128-bit lanes of the message, lane 0
// first, each in the layout described above; VPCLMULQDQ multiplies the four
// lanes independently, so the 128-bit folding algebra carries over per lane.
// Four registers (256 bytes) are folded 2048 bits per iteration, merged into one
// register with 512-bit folds, and its lanes are then merged into a single
// 128-bit lane that finishes through the PCLMUL code (16-byte folds + reduce128).
// ---------------------------------------------------------------------------

// Inputs shorter than this go to the PCLMUL kernel: four registers must be filled at least once.
constexpr std::size_t kVpclmulMinSize = 256;

PIVOT_CRC32_VPCLMUL_TARGET inline __m512i load512(const unsigned char* p) noexcept {
  return _mm512_loadu_si512(p);
}

// Packs two constants into every 128-bit lane: `lo` multiplies each lane's low qword, `hi` its
// high. (GCC 12 warns falsely about _mm512_undefined_* inside the broadcast/extract intrinsics, so
// this file sticks to set/maskz forms.)
PIVOT_CRC32_VPCLMUL_TARGET inline __m512i pack512(std::uint64_t lo, std::uint64_t hi) noexcept {
  const auto l = static_cast<long long>(lo);
  const auto h = static_cast<long long>(hi);
  return _mm512_set_epi64(h, l, h, l, h, l, h, l);
}

// Returns fold(lane, k) ^ next for each of the four lanes (one three-way XOR).
PIVOT_CRC32_VPCLMUL_TARGET inline __m512i fold512_xor(__m512i lanes, __m512i k,
                                                      __m512i next) noexcept {
  return _mm512_ternarylogic_epi64(_mm512_clmulepi64_epi128(lanes, k, 0x00),
                                   _mm512_clmulepi64_epi128(lanes, k, 0x11), next, 0x96);
}

// Advances the raw register over n bytes; requires n >= 256 and n % 16 == 0.
PIVOT_CRC32_VPCLMUL_TARGET std::uint32_t update_raw_vpclmul(std::uint32_t reg,
                                                            const unsigned char* p,
                                                            std::size_t n) noexcept {
  // The incoming register is XORed onto the first 32 message bits (see the file comment).
  __m512i z0 = _mm512_xor_si512(load512(p),
                                _mm512_zextsi128_si512(_mm_cvtsi32_si128(static_cast<int>(reg))));
  __m512i z1 = load512(p + 64);
  __m512i z2 = load512(p + 128);
  __m512i z3 = load512(p + 192);
  p += 256;
  n -= 256;
  // Main loop: four independent registers (16 lanes), each moved 2048 bits on.
  const __m512i k2048 = pack512(kFold.fold2048_lo, kFold.fold2048_hi);
  for (; n >= 256; n -= 256, p += 256) {
    z0 = fold512_xor(z0, k2048, load512(p));
    z1 = fold512_xor(z1, k2048, load512(p + 64));
    z2 = fold512_xor(z2, k2048, load512(p + 128));
    z3 = fold512_xor(z3, k2048, load512(p + 192));
  }
  // Merge the registers: each one is 512 bits ahead of the next.
  const __m512i k512 = pack512(kFold.fold512_lo, kFold.fold512_hi);
  __m512i z = fold512_xor(z0, k512, z1);
  z = fold512_xor(z, k512, z2);
  z = fold512_xor(z, k512, z3);
  // Remaining whole 64-byte blocks, one register at a time.
  for (; n >= 64; n -= 64, p += 64) z = fold512_xor(z, k512, load512(p));
  // Merge the four lanes: lane j is (3 - j) * 128 bits ahead of lane 3, which needs no fold.
  // Lane 3's constants are zero, so its products vanish and the masked copy of z supplies it.
  const __m512i k_lanes = _mm512_set_epi64(
      0, 0, static_cast<long long>(kFold.fold128_hi), static_cast<long long>(kFold.fold128_lo),
      static_cast<long long>(kFold.fold256_hi), static_cast<long long>(kFold.fold256_lo),
      static_cast<long long>(kFold.fold384_hi), static_cast<long long>(kFold.fold384_lo));
  const __m512i parts = fold512_xor(z, k_lanes, _mm512_maskz_mov_epi64(0xC0, z));
  const __m256i half = _mm256_xor_si256(_mm512_maskz_extracti64x4_epi64(0xF, parts, 0),
                                        _mm512_maskz_extracti64x4_epi64(0xF, parts, 1));
  __m128i r = _mm_xor_si128(_mm256_castsi256_si128(half), _mm256_extracti128_si256(half, 1));
  // Remaining whole 16-byte blocks, one lane at a time.
  const __m128i k128 = pack(kFold.fold128_lo, kFold.fold128_hi);
  for (; n >= 16; n -= 16, p += 16) r = _mm_xor_si128(fold(r, k128), load128(p));
  return reduce128(r);
}

// True when the OS saves the SSE, AVX and AVX-512 (opmask, ZMM0-15 high halves,
// ZMM16-31) register state, i.e. XCR0 bits 1-2 and 5-7 are all set.
bool os_saves_zmm_state() noexcept {
  unsigned eax = 0;
  unsigned ebx = 0;
  unsigned ecx = 0;
  unsigned edx = 0;
  // XGETBV faults unless the OS has enabled it (CPUID.1:ECX.OSXSAVE).
  if (__get_cpuid(1, &eax, &ebx, &ecx, &edx) == 0 || (ecx & bit_OSXSAVE) == 0) return false;
  unsigned xcr0_lo = 0;
  unsigned xcr0_hi = 0;
  __asm__ volatile("xgetbv" : "=a"(xcr0_lo), "=d"(xcr0_hi) : "c"(0u));
  constexpr unsigned kZmmStateMask = (1u << 1) | (1u << 2) | (1u << 5) | (1u << 6) | (1u << 7);
  return (xcr0_lo & kZmmStateMask) == kZmmStateMask;
}

#endif  // PIVOT_CRC32_HAVE_PCLMUL

// ---------------------------------------------------------------------------
// Dispatch.
// ---------------------------------------------------------------------------

using UpdateFn = std::uint32_t (*)(std::uint32_t, const void*, std::size_t) noexcept;

// The kernel kAuto stands for on this CPU: the fastest one available.
UpdateFn best_kernel() noexcept {
  if (crc32_vpclmul_available()) return &internal::crc32_update_vpclmul;
  if (crc32_pclmul_available()) return &internal::crc32_update_pclmul;
  return &internal::crc32_update_ref;
}

// The kernel in use; a function-local static, so the CPU probe runs once and thread-safely.
std::atomic<UpdateFn>& active_kernel() noexcept {
  static std::atomic<UpdateFn> kernel{best_kernel()};
  return kernel;
}

}  // namespace

namespace internal {

std::uint32_t crc32_update_ref(std::uint32_t crc, const void* data, std::size_t size) noexcept {
  // Public CRCs are complemented raw registers (init and final XOR are both all-ones).
  return ~update_raw_ref(~crc, static_cast<const unsigned char*>(data), size);
}

std::uint32_t crc32_update_pclmul(std::uint32_t crc, const void* data, std::size_t size) noexcept {
#if PIVOT_CRC32_HAVE_PCLMUL
  // Short inputs do not amortize the lane setup and final reduction.
  if (size < kPclmulMinSize) return crc32_update_ref(crc, data, size);
  // Vector kernel for whole 16-byte blocks, table kernel for the rest.
  const auto* p = static_cast<const unsigned char*>(data);
  const std::size_t bulk = size & ~std::size_t{15};
  const std::uint32_t reg = update_raw_pclmul(~crc, p, bulk);
  return crc32_update_ref(~reg, p + bulk, size - bulk);
#else
  // No vector kernel on this target; stay correct anyway.
  return crc32_update_ref(crc, data, size);
#endif
}

std::uint32_t crc32_update_vpclmul(std::uint32_t crc, const void* data, std::size_t size) noexcept {
#if PIVOT_CRC32_HAVE_PCLMUL
  // Short inputs do not fill the four registers; the 128-bit kernel handles them.
  if (size < kVpclmulMinSize) return crc32_update_pclmul(crc, data, size);
  // Vector kernel for whole 16-byte blocks, table kernel for the rest.
  const auto* p = static_cast<const unsigned char*>(data);
  const std::size_t bulk = size & ~std::size_t{15};
  const std::uint32_t reg = update_raw_vpclmul(~crc, p, bulk);
  return crc32_update_ref(~reg, p + bulk, size - bulk);
#else
  // No vector kernel on this target; stay correct anyway.
  return crc32_update_ref(crc, data, size);
#endif
}

Crc32FoldConstants crc32_fold_constants() noexcept { return kFold; }

}  // namespace internal

std::uint32_t crc32_update(std::uint32_t crc, const void* data, std::size_t size) noexcept {
  // Relaxed is enough: the pointer only selects code, it publishes no data.
  return active_kernel().load(std::memory_order_relaxed)(crc, data, size);
}

std::uint32_t crc32(const void* data, std::size_t size) noexcept {
  return crc32_update(0, data, size);
}

std::uint32_t crc32_combine(std::uint32_t crc_a, std::uint32_t crc_b,
                            std::uint64_t size_b) noexcept {
  // crc(A||B) = crc(A) * x^(8*len(B)) + crc(B) mod P; the init and final XOR terms cancel.
  return mul_mod(crc_a, x_pow(size_b, 3)) ^ crc_b;
}

bool set_crc32_path(Crc32Path path) noexcept {
  // Map the request to a kernel, refusing one this CPU cannot run.
  UpdateFn kernel = nullptr;
  switch (path) {
    case Crc32Path::kAuto:
      kernel = best_kernel();
      break;
    case Crc32Path::kReference:
      kernel = &internal::crc32_update_ref;
      break;
    case Crc32Path::kPclmul:
      if (!crc32_pclmul_available()) return false;
      kernel = &internal::crc32_update_pclmul;
      break;
    case Crc32Path::kVpclmul:
      if (!crc32_vpclmul_available()) return false;
      kernel = &internal::crc32_update_vpclmul;
      break;
    default:
      return false;
  }
  active_kernel().store(kernel, std::memory_order_relaxed);
  return true;
}

Crc32Path active_crc32_path() noexcept {
  const UpdateFn kernel = active_kernel().load(std::memory_order_relaxed);
  if (kernel == &internal::crc32_update_vpclmul) return Crc32Path::kVpclmul;
  if (kernel == &internal::crc32_update_pclmul) return Crc32Path::kPclmul;
  return Crc32Path::kReference;
}

bool crc32_pclmul_available() noexcept {
#if PIVOT_CRC32_HAVE_PCLMUL
  // Probe once; __builtin_cpu_init makes the probe safe even during static initialization.
  static const bool available = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("pclmul") && __builtin_cpu_supports("sse4.1");
  }();
  return available;
#else
  return false;
#endif
}

bool crc32_vpclmul_available() noexcept {
#if PIVOT_CRC32_HAVE_PCLMUL
  // Probe once: CPU features first, then whether the OS saves the 512-bit register state.
  static const bool available = [] {
    __builtin_cpu_init();
    return crc32_pclmul_available() && __builtin_cpu_supports("avx512f") &&
           __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
           __builtin_cpu_supports("vpclmulqdq") && os_saves_zmm_state();
  }();
  return available;
#else
  return false;
#endif
}

}  // namespace pivot::logs
