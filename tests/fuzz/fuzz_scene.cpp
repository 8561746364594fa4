// Scene JSON: parsing and validation (every number checked before it could reach a renderer).
#include <cstddef>
#include <cstdint>
#include <string>

#include "pivot/sim/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pivot::sim::Scene scene;
  (void)pivot::sim::scene_from_json(std::string(reinterpret_cast<const char*>(data), size), scene);
  return 0;
}
