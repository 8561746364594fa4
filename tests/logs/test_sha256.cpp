// SHA-256 against the FIPS 180-4 examples and against coreutils' sha256sum.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "pivot/logs/sha256.hpp"

namespace pivot::logs {
namespace {

std::string hex(const std::string& text) {
  Sha256 sha;
  sha.update(text.data(), text.size());
  return to_hex(sha.finish());
}

TEST(Sha256, FipsExamples) {
  EXPECT_EQ(hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, PiecesOfEverySizeGiveTheSameDigest) {
  std::string text;
  for (int i = 0; i < 300; ++i) text += static_cast<char>(i * 7 + 3);
  const std::string whole = hex(text);
  for (std::size_t piece : {1, 3, 55, 56, 63, 64, 65, 128, 299}) {
    Sha256 sha;
    for (std::size_t i = 0; i < text.size(); i += piece)
      sha.update(text.data() + i, std::min(piece, text.size() - i));
    EXPECT_EQ(to_hex(sha.finish()), whole) << piece;
  }
}

TEST(Sha256, FileAgreesWithSha256sum) {
  const std::string path = std::string(PIVOT_TEST_SCRATCH_DIR) + "/sha256_input.bin";
  {
    std::ofstream out(path, std::ios::binary);
    for (int i = 0; i < 200000; ++i) out.put(static_cast<char>((i * 2654435761u) >> 24));
  }
  std::string ours;
  ASSERT_TRUE(sha256_file(path, ours).is_ok());
  std::FILE* p = popen(("sha256sum " + path).c_str(), "r");
  ASSERT_NE(p, nullptr);
  char line[128] = {};
  ASSERT_NE(std::fgets(line, sizeof line, p), nullptr);
  pclose(p);
  EXPECT_EQ(ours, std::string(line).substr(0, 64));
}

TEST(Sha256, MissingFileIsAnError) {
  std::string out;
  const Status s = sha256_file("/nonexistent/model.pvw", out);
  ASSERT_FALSE(s.is_ok());
  EXPECT_EQ(s.message(), "/nonexistent/model.pvw: No such file or directory");
}

}  // namespace
}  // namespace pivot::logs
