// The weight file: header, tensors, checksum, config and its limits. Each input is also parsed
// with its trailing checksum made right, so that mutations reach past the checksum check.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "pivot/inference/weights.hpp"
#include "pivot/logs/crc32.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pivot::inference::WeightFile w;
  (void)pivot::inference::parse_weights(data, size, &w);
  if (size < 4) return 0;
  std::vector<std::uint8_t> fixed(data, data + size);
  const std::uint32_t crc = pivot::logs::crc32(fixed.data(), size - 4);
  std::memcpy(fixed.data() + size - 4, &crc, 4);
  (void)pivot::inference::parse_weights(fixed.data(), fixed.size(), &w);
  return 0;
}
