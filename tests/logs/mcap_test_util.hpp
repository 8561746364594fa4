// Shared helpers for the MCAP tests: a seeded content generator and a sidecar that tells the
// independent Node reader (tests/node/read_logs.mjs) what a test wrote.
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_writer.hpp"

namespace pivot::logs::testing {

inline std::string base64(const std::uint8_t* p, std::size_t n) {
  static constexpr char k[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t v =
        (p[i] << 16) | ((i + 1 < n ? p[i + 1] : 0) << 8) | (i + 2 < n ? p[i + 2] : 0);
    out += k[v >> 18];
    out += k[(v >> 12) & 63];
    out += i + 1 < n ? k[(v >> 6) & 63] : '=';
    out += i + 2 < n ? k[v & 63] : '=';
  }
  return out;
}
inline std::string base64(const Bytes& b) { return base64(b.data(), b.size()); }

// A message as the test wrote it, with its topic.
struct WrittenMessage {
  std::string topic;
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  Bytes data;
  std::string decoded_json;  // canonical JSON for protobuf messages; empty otherwise
};

// What a test expects an independent reader to find in one of its logs.
struct Sidecar {
  std::vector<WrittenMessage> messages;
  std::vector<Attachment> attachments;
  std::vector<Metadata> metadata;
  std::vector<std::string> schema_names;

  void write(const std::string& mcap_path) const {
    nlohmann::json j;
    j["schemas"] = schema_names;
    j["messages"] = nlohmann::json::array();
    for (const auto& m : messages) {
      nlohmann::json e{{"topic", m.topic},
                       {"sequence", m.sequence},
                       {"log_time", std::to_string(m.log_time)},
                       {"publish_time", std::to_string(m.publish_time)},
                       {"data_base64", base64(m.data)}};
      if (!m.decoded_json.empty()) e["decoded"] = nlohmann::json::parse(m.decoded_json);
      j["messages"].push_back(std::move(e));
    }
    j["attachments"] = nlohmann::json::array();
    for (const auto& a : attachments) {
      j["attachments"].push_back({{"name", a.name},
                                  {"media_type", a.media_type},
                                  {"log_time", std::to_string(a.log_time)},
                                  {"create_time", std::to_string(a.create_time)},
                                  {"data_base64", base64(a.data)}});
    }
    j["metadata"] = nlohmann::json::array();
    for (const auto& m : metadata)
      j["metadata"].push_back({{"name", m.name}, {"metadata", m.metadata}});
    std::ofstream(mcap_path + ".expect.json") << j.dump();
  }
};

inline Bytes random_bytes(std::mt19937& rng, std::size_t n) {
  Bytes b(n);
  std::uniform_int_distribution<int> d(0, 255);
  for (auto& x : b) x = static_cast<std::uint8_t>(d(rng));
  return b;
}

// Logs here are read back by the independent Node reader after the tests that write them.
inline std::string log_dir() { return PIVOT_TEST_LOG_DIR; }
// Scratch files (tampered, truncated) that no other test reads; made on first use.
inline std::string scratch_dir() {
  const std::string dir = std::string(PIVOT_TEST_LOG_DIR) + "/../test-scratch";
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace pivot::logs::testing
