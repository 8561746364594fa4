// Tests for pivot::logs CRC-32 against an independent bit-by-bit oracle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "pivot/logs/crc32.hpp"

namespace {

using pivot::logs::active_crc32_path;
using pivot::logs::crc32;
using pivot::logs::crc32_combine;
using pivot::logs::crc32_pclmul_available;
using pivot::logs::crc32_update;
using pivot::logs::crc32_vpclmul_available;
using pivot::logs::Crc32Path;
using pivot::logs::set_crc32_path;
namespace internal = pivot::logs::internal;

// Generator polynomial in normal form (bit i = x^i), without the x^32 term.
constexpr std::uint32_t kPolyNormal = 0x04C11DB7u;

// Reverses the low `bits` bits of v.
std::uint64_t reflect(std::uint64_t v, int bits) {
  std::uint64_t out = 0;
  for (int i = 0; i < bits; ++i) out |= ((v >> i) & 1u) << (bits - 1 - i);
  return out;
}

// Oracle: the textbook MSB-first shift register with reflected input/output
// (Rocksoft model: width 32, poly 04C11DB7, init/xorout FFFFFFFF, refin/refout).
constexpr std::uint32_t kOracleInit = 0xFFFFFFFFu;

// Shifts one message byte through the oracle's register.
std::uint32_t oracle_absorb(std::uint32_t reg, unsigned char byte) {
  reg ^= static_cast<std::uint32_t>(reflect(byte, 8)) << 24;
  for (int bit = 0; bit < 8; ++bit) reg = (reg & 0x80000000u) ? (reg << 1) ^ kPolyNormal : reg << 1;
  return reg;
}

// Turns the oracle's register into the published CRC value.
std::uint32_t oracle_finish(std::uint32_t reg) {
  return static_cast<std::uint32_t>(reflect(reg, 32)) ^ 0xFFFFFFFFu;
}

std::uint32_t oracle_crc32(const unsigned char* p, std::size_t n) {
  std::uint32_t reg = kOracleInit;
  for (std::size_t i = 0; i < n; ++i) reg = oracle_absorb(reg, p[i]);
  return oracle_finish(reg);
}

// Oracle CRCs of every prefix p[0, k) for k = 0..n, in one pass.
std::vector<std::uint32_t> oracle_prefix_crcs(const unsigned char* p, std::size_t n) {
  std::vector<std::uint32_t> out;
  out.reserve(n + 1);
  std::uint32_t reg = kOracleInit;
  out.push_back(oracle_finish(reg));
  for (std::size_t i = 0; i < n; ++i) {
    reg = oracle_absorb(reg, p[i]);
    out.push_back(oracle_finish(reg));
  }
  return out;
}

// Seeded random bytes so failures reproduce.
std::vector<unsigned char> random_bytes(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<unsigned char> out(n);
  for (auto& b : out) b = static_cast<unsigned char>(rng() & 0xFFu);
  return out;
}

// x^e mod P in normal form by repeated multiplication by x.
std::uint32_t x_pow_mod_normal(unsigned e) {
  std::uint32_t r = 1;
  for (unsigned i = 0; i < e; ++i) r = (r & 0x80000000u) ? (r << 1) ^ kPolyNormal : r << 1;
  return r;
}

// Expected kernel constant for x^e mod P in the 33-bit reflected layout.
std::uint64_t expected_fold_constant(unsigned e) { return reflect(x_pow_mod_normal(e), 32) << 1; }

// Carry-less product of two polynomials of degree <= 32 (normal form), as {high, low} words.
std::pair<std::uint64_t, std::uint64_t> clmul_normal(std::uint64_t a, std::uint64_t b) {
  std::uint64_t hi = 0;
  std::uint64_t lo = 0;
  for (int i = 0; i <= 32; ++i) {
    if (((a >> i) & 1u) == 0) continue;
    lo ^= b << i;
    if (i != 0) hi ^= b >> (64 - i);
  }
  return {hi, lo};
}

const char kCheckInput[] = "123456789";

// ---------------------------------------------------------------------------
// Path-independent behaviour.
// ---------------------------------------------------------------------------

TEST(Crc32Oracle, MatchesPublishedCheckValue) {
  // Guards the oracle itself before it judges anything else.
  EXPECT_EQ(oracle_crc32(reinterpret_cast<const unsigned char*>(kCheckInput), 9), 0xCBF43926u);
}

TEST(Crc32, CheckValue) {
  EXPECT_EQ(crc32(kCheckInput, 9), 0xCBF43926u);
  EXPECT_EQ(internal::crc32_update_ref(0, kCheckInput, 9), 0xCBF43926u);
}

TEST(Crc32, EmptyInput) {
  EXPECT_EQ(crc32(nullptr, 0), 0u);
  EXPECT_EQ(crc32("", 0), 0u);
  // Updating with nothing must leave any CRC untouched.
  EXPECT_EQ(crc32_update(0xDEADBEEFu, nullptr, 0), 0xDEADBEEFu);
}

TEST(Crc32, KnownVectors) {
  // Well-known zlib values pin down the byte order of the public result.
  EXPECT_EQ(crc32("a", 1), 0xE8B7BE43u);
  const std::string fox = "The quick brown fox jumps over the lazy dog";
  EXPECT_EQ(crc32(fox.data(), fox.size()), 0x414FA339u);
}

TEST(Crc32, FoldConstantsAreDerivedFromXPowModP) {
  const auto k = internal::crc32_fold_constants();
  EXPECT_EQ(k.fold2048_lo, expected_fold_constant(2048 + 32));
  EXPECT_EQ(k.fold2048_hi, expected_fold_constant(2048 - 32));
  EXPECT_EQ(k.fold512_lo, expected_fold_constant(512 + 32));
  EXPECT_EQ(k.fold512_hi, expected_fold_constant(512 - 32));
  EXPECT_EQ(k.fold384_lo, expected_fold_constant(384 + 32));
  EXPECT_EQ(k.fold384_hi, expected_fold_constant(384 - 32));
  EXPECT_EQ(k.fold256_lo, expected_fold_constant(256 + 32));
  EXPECT_EQ(k.fold256_hi, expected_fold_constant(256 - 32));
  EXPECT_EQ(k.fold128_lo, expected_fold_constant(128 + 32));
  EXPECT_EQ(k.fold128_hi, expected_fold_constant(128 - 32));
  EXPECT_EQ(k.reduce96, expected_fold_constant(96));
  EXPECT_EQ(k.reduce64, expected_fold_constant(64));
  // P (with x^32) maps to bit 0 plus the reflected low part shifted up.
  EXPECT_EQ(k.poly, reflect((std::uint64_t{1} << 32) | kPolyNormal, 33));
  // mu = floor(x^64 / P) exactly when x^64 - mu*P has degree < 32.
  const auto [hi, lo] =
      clmul_normal(reflect(k.barrett_mu, 33), (std::uint64_t{1} << 32) | kPolyNormal);
  EXPECT_EQ(hi, 1u);
  EXPECT_EQ(lo >> 32, 0u);
}

TEST(Crc32, CombineMatchesConcatenation) {
  std::mt19937 rng(1234);
  const auto data = random_bytes(70000, 99);
  std::uniform_int_distribution<std::size_t> size_dist(0, 33000);
  // Random split points, forcing empty halves on some rounds.
  for (int round = 0; round < 200; ++round) {
    std::size_t size_a = size_dist(rng);
    std::size_t size_b = size_dist(rng);
    if (round % 10 == 0) size_a = 0;
    if (round % 10 == 1) size_b = 0;
    const std::uint32_t crc_a = crc32(data.data(), size_a);
    const std::uint32_t crc_b = crc32(data.data() + size_a, size_b);
    EXPECT_EQ(crc32_combine(crc_a, crc_b, size_b), crc32(data.data(), size_a + size_b))
        << "size_a=" << size_a << " size_b=" << size_b;
  }
}

TEST(Crc32, CombineIsAssociativeForHugeLengths) {
  // Lengths beyond any buffer exercise the high bits of size_b.
  std::mt19937_64 rng(77);
  for (int round = 0; round < 50; ++round) {
    const auto a = static_cast<std::uint32_t>(rng());
    const auto b = static_cast<std::uint32_t>(rng());
    const auto c = static_cast<std::uint32_t>(rng());
    const std::uint64_t len_b = rng() >> 2;
    const std::uint64_t len_c = rng() >> 2;
    EXPECT_EQ(crc32_combine(crc32_combine(a, b, len_b), c, len_c),
              crc32_combine(a, crc32_combine(b, c, len_c), len_b + len_c));
  }
}

TEST(Crc32, CombineWithZeroBlocks) {
  // crc of N zero bytes, combined, must equal hashing them directly.
  const std::vector<unsigned char> zeros(5000, 0);
  const std::uint32_t crc_a = crc32(kCheckInput, 9);
  for (std::size_t n : {1u, 2u, 3u, 4u, 7u, 8u, 1000u, 4999u, 5000u}) {
    std::vector<unsigned char> joined(kCheckInput, kCheckInput + 9);
    joined.insert(joined.end(), zeros.begin(), zeros.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_EQ(crc32_combine(crc_a, crc32(zeros.data(), n), n), crc32(joined.data(), joined.size()));
  }
}

// ---------------------------------------------------------------------------
// Path selection.
// ---------------------------------------------------------------------------

class Crc32PathSelection : public ::testing::Test {
 protected:
  // Leave the process-wide choice as other tests expect it.
  void TearDown() override { EXPECT_TRUE(set_crc32_path(Crc32Path::kAuto)); }
};

TEST_F(Crc32PathSelection, AutoPicksFastestAvailable) {
  ASSERT_TRUE(set_crc32_path(Crc32Path::kAuto));
  const Crc32Path expected = crc32_vpclmul_available()  ? Crc32Path::kVpclmul
                             : crc32_pclmul_available() ? Crc32Path::kPclmul
                                                        : Crc32Path::kReference;
  EXPECT_EQ(active_crc32_path(), expected);
  // kAuto is a request, never a state, even after switching away and back.
  ASSERT_TRUE(set_crc32_path(Crc32Path::kReference));
  ASSERT_TRUE(set_crc32_path(Crc32Path::kAuto));
  EXPECT_EQ(active_crc32_path(), expected);
}

TEST_F(Crc32PathSelection, VpclmulImpliesPclmul) {
  // The VPCLMUL kernel hands short inputs to the PCLMUL kernel, so it must be runnable too.
  EXPECT_TRUE(!crc32_vpclmul_available() || crc32_pclmul_available());
}

TEST_F(Crc32PathSelection, ReferenceCanAlwaysBeForced) {
  ASSERT_TRUE(set_crc32_path(Crc32Path::kReference));
  EXPECT_EQ(active_crc32_path(), Crc32Path::kReference);
  EXPECT_EQ(crc32(kCheckInput, 9), 0xCBF43926u);
}

TEST_F(Crc32PathSelection, PclmulForcedOnlyWhenSupported) {
  ASSERT_TRUE(set_crc32_path(Crc32Path::kReference));
  if (!crc32_pclmul_available()) {
    // Refused, and the previous choice stays in force.
    EXPECT_FALSE(set_crc32_path(Crc32Path::kPclmul));
    EXPECT_EQ(active_crc32_path(), Crc32Path::kReference);
    GTEST_SKIP() << "CPU lacks PCLMULQDQ/SSE4.1: only the refusal was checked";
  }
  ASSERT_TRUE(set_crc32_path(Crc32Path::kPclmul));
  EXPECT_EQ(active_crc32_path(), Crc32Path::kPclmul);
  const auto data = random_bytes(10000, 5);
  EXPECT_EQ(crc32(data.data(), data.size()), oracle_crc32(data.data(), data.size()));
}

TEST_F(Crc32PathSelection, VpclmulForcedOnlyWhenSupported) {
  ASSERT_TRUE(set_crc32_path(Crc32Path::kReference));
  if (!crc32_vpclmul_available()) {
    // Refused, and the previous choice stays in force.
    EXPECT_FALSE(set_crc32_path(Crc32Path::kVpclmul));
    EXPECT_EQ(active_crc32_path(), Crc32Path::kReference);
    GTEST_SKIP() << "CPU or OS lacks AVX-512F/BW/VL + VPCLMULQDQ: only the refusal was checked";
  }
  ASSERT_TRUE(set_crc32_path(Crc32Path::kVpclmul));
  EXPECT_EQ(active_crc32_path(), Crc32Path::kVpclmul);
  const auto data = random_bytes(10000, 5);
  EXPECT_EQ(crc32(data.data(), data.size()), oracle_crc32(data.data(), data.size()));
}

TEST_F(Crc32PathSelection, SwitchesBetweenAllAvailablePaths) {
  const auto data = random_bytes(7000, 13);
  const std::uint32_t expected = oracle_crc32(data.data(), data.size());
  std::vector<Crc32Path> paths = {Crc32Path::kReference};
  if (crc32_pclmul_available()) paths.push_back(Crc32Path::kPclmul);
  if (crc32_vpclmul_available()) paths.push_back(Crc32Path::kVpclmul);
  // Every ordered pair of switches lands on the requested kernel and hashes correctly.
  for (Crc32Path from : paths) {
    for (Crc32Path to : paths) {
      ASSERT_TRUE(set_crc32_path(from));
      ASSERT_TRUE(set_crc32_path(to));
      EXPECT_EQ(active_crc32_path(), to);
      EXPECT_EQ(crc32(data.data(), data.size()), expected);
    }
  }
}

TEST_F(Crc32PathSelection, InvalidPathIsRejected) {
  ASSERT_TRUE(set_crc32_path(Crc32Path::kReference));
  EXPECT_FALSE(set_crc32_path(static_cast<Crc32Path>(42)));
  EXPECT_EQ(active_crc32_path(), Crc32Path::kReference);
}

// ---------------------------------------------------------------------------
// Each kernel against the oracle.
// ---------------------------------------------------------------------------

// True when the CPU can run the kernel behind `path`.
bool path_available(Crc32Path path) {
  switch (path) {
    case Crc32Path::kPclmul:
      return crc32_pclmul_available();
    case Crc32Path::kVpclmul:
      return crc32_vpclmul_available();
    default:
      return true;
  }
}

// Calls the kernel behind `path` directly (no dispatch).
std::uint32_t kernel_update(Crc32Path path, std::uint32_t crc, const unsigned char* p,
                            std::size_t n) {
  switch (path) {
    case Crc32Path::kPclmul:
      return internal::crc32_update_pclmul(crc, p, n);
    case Crc32Path::kVpclmul:
      return internal::crc32_update_vpclmul(crc, p, n);
    default:
      return internal::crc32_update_ref(crc, p, n);
  }
}

// Start offsets 0..63 reach every alignment of a 16-byte lane and a 64-byte register.
constexpr std::size_t kOffsets = 64;

class Crc32Kernel : public ::testing::TestWithParam<Crc32Path> {
 protected:
  void SetUp() override {
    // Running a vector kernel on a CPU without it would fault, so skip instead.
    if (GetParam() == Crc32Path::kPclmul && !crc32_pclmul_available()) {
      GTEST_SKIP() << "CPU lacks PCLMULQDQ/SSE4.1: PCLMUL kernel not tested";
    }
    if (GetParam() == Crc32Path::kVpclmul && !crc32_vpclmul_available()) {
      GTEST_SKIP() << "CPU or OS lacks AVX-512F/BW/VL + VPCLMULQDQ: VPCLMUL kernel not tested";
    }
  }

  // The kernel under test, called directly (no dispatch).
  static std::uint32_t update(std::uint32_t crc, const unsigned char* p, std::size_t n) {
    return kernel_update(GetParam(), crc, p, n);
  }

  // Compares the kernel with the oracle for one size at every start offset 0..kOffsets-1.
  static void check_all_offsets(const std::vector<unsigned char>& buf, std::size_t size) {
    for (std::size_t offset = 0; offset < kOffsets; ++offset) {
      const unsigned char* p = buf.data() + offset;
      ASSERT_EQ(update(0, p, size), oracle_crc32(p, size))
          << "size=" << size << " offset=" << offset;
    }
  }
};

TEST_P(Crc32Kernel, CheckValue) {
  const auto* p = reinterpret_cast<const unsigned char*>(kCheckInput);
  EXPECT_EQ(update(0, p, 9), 0xCBF43926u);
}

TEST_P(Crc32Kernel, MatchesOracleForSmallSizesAndOffsets) {
  // Every size up to 1100 crosses each VPCLMUL branch (256-byte loop, 64- and 16-byte
  // steps, table tail) several times, and the PCLMUL and table kernels' branches too.
  constexpr std::size_t kMaxSize = 1100;
  const auto buf = random_bytes(kMaxSize + kOffsets, 1);
  for (std::size_t offset = 0; offset < kOffsets; ++offset) {
    const unsigned char* p = buf.data() + offset;
    const auto expected = oracle_prefix_crcs(p, kMaxSize);
    for (std::size_t size = 0; size <= kMaxSize; ++size) {
      ASSERT_EQ(update(0, p, size), expected[size]) << "size=" << size << " offset=" << offset;
    }
  }
}

TEST_P(Crc32Kernel, MatchesOracleForLargeSizesAndOffsets) {
  for (std::size_t size : {std::size_t{4096}, std::size_t{65537}, (std::size_t{1} << 20) + 13}) {
    check_all_offsets(random_bytes(size + kOffsets, static_cast<std::uint32_t>(size)), size);
  }
}

TEST_P(Crc32Kernel, MatchesOracleForUniformBytes) {
  // All-zero and all-ones inputs catch init/final-XOR slips that random data can hide.
  for (unsigned char fill : {0x00, 0xFF}) {
    const std::vector<unsigned char> buf(1000, fill);
    for (std::size_t size :
         {std::size_t{0}, std::size_t{4}, std::size_t{64}, std::size_t{256}, std::size_t{1000}}) {
      EXPECT_EQ(update(0, buf.data(), size), oracle_crc32(buf.data(), size));
    }
  }
}

TEST_P(Crc32Kernel, IncrementalUpdateMatchesOneShot) {
  const auto data = random_bytes(200000, 7);
  const std::uint32_t expected = oracle_crc32(data.data(), data.size());
  std::mt19937 rng(42);
  // Chunk sizes from tiny to several lanes' worth, so every kernel branch sees a running CRC.
  std::uniform_int_distribution<std::size_t> chunk_dist(0, 3000);
  for (int round = 0; round < 20; ++round) {
    std::uint32_t crc = 0;
    for (std::size_t pos = 0; pos < data.size();) {
      const std::size_t n = std::min(chunk_dist(rng), data.size() - pos);
      crc = update(crc, data.data() + pos, n);
      pos += n;
    }
    EXPECT_EQ(crc, expected) << "round=" << round;
  }
}

TEST_P(Crc32Kernel, ContinuesAcrossKernels) {
  // A CRC started by one kernel must be continuable by the other.
  const auto data = random_bytes(5000, 11);
  const std::uint32_t head = internal::crc32_update_ref(0, data.data(), 1234);
  EXPECT_EQ(update(head, data.data() + 1234, data.size() - 1234),
            oracle_crc32(data.data(), data.size()));
  const std::uint32_t head2 = update(0, data.data(), 4000);
  EXPECT_EQ(internal::crc32_update_ref(head2, data.data() + 4000, 1000),
            oracle_crc32(data.data(), 5000));
}

TEST_P(Crc32Kernel, IncrementalUpdateAcrossRandomKernels) {
  // Each chunk goes to a randomly chosen available kernel, the kernel under test being
  // one of them, so running CRCs cross between kernels at arbitrary lengths and offsets.
  std::vector<Crc32Path> paths = {Crc32Path::kReference, Crc32Path::kPclmul, Crc32Path::kVpclmul};
  paths.erase(
      std::remove_if(paths.begin(), paths.end(), [](Crc32Path p) { return !path_available(p); }),
      paths.end());
  const auto data = random_bytes(100000, 17);
  const std::uint32_t expected = oracle_crc32(data.data(), data.size());
  std::mt19937 rng(43);
  std::uniform_int_distribution<std::size_t> chunk_dist(0, 2500);
  std::uniform_int_distribution<std::size_t> path_dist(0, paths.size() - 1);
  for (int round = 0; round < 20; ++round) {
    std::uint32_t crc = 0;
    for (std::size_t pos = 0, chunk = 0; pos < data.size(); ++chunk) {
      const std::size_t n = std::min(chunk_dist(rng), data.size() - pos);
      // Every other chunk uses the kernel under test.
      const Crc32Path path = chunk % 2 == 0 ? GetParam() : paths[path_dist(rng)];
      crc = kernel_update(path, crc, data.data() + pos, n);
      pos += n;
    }
    EXPECT_EQ(crc, expected) << "round=" << round;
  }
}

TEST_P(Crc32Kernel, DispatchUsesForcedKernel) {
  ASSERT_TRUE(set_crc32_path(GetParam()));
  EXPECT_EQ(active_crc32_path(), GetParam());
  const auto data = random_bytes(3000, 3);
  EXPECT_EQ(crc32(data.data(), data.size()), oracle_crc32(data.data(), data.size()));
  EXPECT_TRUE(set_crc32_path(Crc32Path::kAuto));
}

INSTANTIATE_TEST_SUITE_P(Paths, Crc32Kernel,
                         ::testing::Values(Crc32Path::kReference, Crc32Path::kPclmul,
                                           Crc32Path::kVpclmul),
                         [](const ::testing::TestParamInfo<Crc32Path>& info) {
                           switch (info.param) {
                             case Crc32Path::kPclmul:
                               return std::string("Pclmul");
                             case Crc32Path::kVpclmul:
                               return std::string("Vpclmul");
                             default:
                               return std::string("Reference");
                           }
                         });

}  // namespace
