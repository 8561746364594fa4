// The .pvw weight file: layout, validation against the config, reading and writing.
#include "pivot/inference/weights.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>

#include "pivot/logs/crc32.hpp"

namespace pivot::inference {

using logs::Status;

namespace {

constexpr char kMagic[8] = {'P', 'I', 'V', 'O', 'T', 'N', 'N', '\0'};
constexpr std::uint32_t kVersion = 1;
constexpr char kModelName[] = "pointnet2_ssg_precondition";

std::string shape_text(const std::vector<std::uint64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  return s + "]";
}

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

void add_linear(std::vector<Tensor>* out, const std::string& prefix, int in, int outw) {
  out->push_back(
      {prefix + ".weight", {static_cast<std::uint64_t>(outw), static_cast<std::uint64_t>(in)}, {}});
  out->push_back({prefix + ".bias", {static_cast<std::uint64_t>(outw)}, {}});
}

void add_mlp(std::vector<Tensor>* out, const std::string& name, int in, const std::vector<int>& w) {
  for (std::size_t i = 0; i < w.size(); ++i) {
    add_linear(out, name + "." + std::to_string(i), in, w[i]);
    in = w[i];
  }
}

// What a model may ask of the engine: a config past these is refused before anything is allocated
// (docs/inference.md). Each bounds memory or time per sample.
constexpr int kMaxWidth = 4096;
constexpr int kMaxPoints = 16384;                                  // object + environment
constexpr std::uint64_t kMaxActivations = std::uint64_t{1} << 24;  // per SA level and sample
constexpr std::uint64_t kMaxBallQuery = std::uint64_t{1} << 26;    // centroids x input points

Status check_widths(const std::string& what, const std::vector<int>& widths) {
  if (widths.empty()) return Status::error("config " + what + " has no layers");
  for (std::size_t i = 0; i < widths.size(); ++i) {
    if (widths[i] < 1 || widths[i] > kMaxWidth) {
      return Status::error("config " + what + "[" + std::to_string(i) +
                           "] = " + std::to_string(widths[i]) + " is not a width in 1.." +
                           std::to_string(kMaxWidth));
    }
  }
  return Status::ok();
}

Status check_sa(const std::string& what, const SetAbstractionConfig& sa, int n_points) {
  if (sa.centroids < 1 || sa.centroids > n_points) {
    return Status::error("config " + what + ".centroids = " + std::to_string(sa.centroids) +
                         " is not in 1.." + std::to_string(n_points));
  }
  if (sa.neighbours < 1 || sa.neighbours > 4096) {
    return Status::error("config " + what + ".neighbours = " + std::to_string(sa.neighbours) +
                         " is not in 1..4096");
  }
  if (!std::isfinite(sa.radius) || sa.radius <= 0.0f || sa.radius > 100.0f) {
    return Status::error("config " + what + ".radius = " + std::to_string(sa.radius) +
                         " is not a length in (0, 100] m");
  }
  PIVOT_RETURN_IF_ERROR(check_widths(what + ".mlp", sa.mlp));
  const std::uint64_t widest =
      static_cast<std::uint64_t>(*std::max_element(sa.mlp.begin(), sa.mlp.end()));
  const std::uint64_t activations =
      static_cast<std::uint64_t>(sa.centroids) * static_cast<std::uint64_t>(sa.neighbours) * widest;
  if (activations > kMaxActivations) {
    return Status::error("config " + what + ": " + std::to_string(sa.centroids) + " centroids x " +
                         std::to_string(sa.neighbours) + " neighbours x " + std::to_string(widest) +
                         " channels = " + std::to_string(activations) +
                         " activations per sample, more than the engine's " +
                         std::to_string(kMaxActivations));
  }
  const std::uint64_t queries =
      static_cast<std::uint64_t>(sa.centroids) * static_cast<std::uint64_t>(n_points);
  if (queries > kMaxBallQuery) {
    return Status::error(
        "config " + what + ": " + std::to_string(sa.centroids) + " centroids over " +
        std::to_string(n_points) + " points = " + std::to_string(queries) +
        " ball-query distances per sample, more than " + std::to_string(kMaxBallQuery));
  }
  return Status::ok();
}

Status check_config(const ModelConfig& c) {
  if (c.model != kModelName) {
    return Status::error("config model is \"" + c.model + "\", expected \"" + kModelName + "\"");
  }
  if (c.n_object_points < 1 || c.n_env_points < 0 ||
      c.n_object_points + static_cast<std::int64_t>(c.n_env_points) > kMaxPoints) {
    return Status::error("config point counts (" + std::to_string(c.n_object_points) + " object, " +
                         std::to_string(c.n_env_points) + " env) out of range (at least 1 object " +
                         "point, at most " + std::to_string(kMaxPoints) + " in all)");
  }
  if (c.param_dim < 0 || c.param_dim > 1024) {
    return Status::error("config param_dim = " + std::to_string(c.param_dim) + " out of range");
  }
  if (c.contact_relative && c.param_dim < 12) {
    return Status::error(
        "config contact_relative needs the contact point q[9..11], but param_dim = " +
        std::to_string(c.param_dim));
  }
  PIVOT_RETURN_IF_ERROR(check_sa("sa1", c.sa1, c.n_object_points + c.n_env_points));
  PIVOT_RETURN_IF_ERROR(check_sa("sa2", c.sa2, c.sa1.centroids));
  PIVOT_RETURN_IF_ERROR(check_widths("sa3_mlp", c.sa3_mlp));
  return check_widths("head", c.head);
}

// Shortest decimal text that reads back as the same float, as a JSON number.
nlohmann::json float_json(float v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return nlohmann::json::parse(std::string(buf, r.ptr));
}

// Little-endian cursor over the file bytes; every read names what it was reading.
class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::size_t offset() const { return offset_; }
  Status need(std::size_t n, const std::string& what) const {
    if (size_ - offset_ < n) {
      return Status::error("truncated weight file at offset " + std::to_string(offset_) +
                           " (reading " + what + ": needs " + std::to_string(n) + " bytes, " +
                           std::to_string(size_ - offset_) + " left)");
    }
    return Status::ok();
  }
  Status u32(std::uint32_t* v, const std::string& what) {
    PIVOT_RETURN_IF_ERROR(need(4, what));
    *v = 0;
    for (int i = 0; i < 4; ++i) *v |= static_cast<std::uint32_t>(data_[offset_ + i]) << (8 * i);
    offset_ += 4;
    return Status::ok();
  }
  Status u64(std::uint64_t* v, const std::string& what) {
    PIVOT_RETURN_IF_ERROR(need(8, what));
    *v = 0;
    for (int i = 0; i < 8; ++i) *v |= static_cast<std::uint64_t>(data_[offset_ + i]) << (8 * i);
    offset_ += 8;
    return Status::ok();
  }
  Status bytes(std::size_t n, const std::uint8_t** p, const std::string& what) {
    PIVOT_RETURN_IF_ERROR(need(n, what));
    *p = data_ + offset_;
    offset_ += n;
    return Status::ok();
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t offset_ = 0;
};

void put_u32(std::vector<std::uint8_t>* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_u64(std::vector<std::uint8_t>* out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

}  // namespace

const Tensor* WeightFile::find(const std::string& name) const {
  for (const Tensor& t : tensors) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

std::vector<Tensor> expected_tensors(const ModelConfig& c) {
  std::vector<Tensor> out;
  add_mlp(&out, "sa1", 4 + c.param_dim, c.sa1.mlp);
  add_mlp(&out, "sa2", 3 + (c.sa1.mlp.empty() ? 0 : c.sa1.mlp.back()), c.sa2.mlp);
  add_mlp(&out, "sa3", 3 + (c.sa2.mlp.empty() ? 0 : c.sa2.mlp.back()), c.sa3_mlp);
  std::vector<int> head = c.head;
  head.push_back(1);
  add_mlp(&out, "head", c.sa3_mlp.empty() ? 0 : c.sa3_mlp.back(), head);
  if (c.dynamics_head) add_linear(&out, "dyn.0", c.head.empty() ? 0 : c.head.back(), 3);
  return out;
}

Status validate_weights(const WeightFile& w) {
  PIVOT_RETURN_IF_ERROR(check_config(w.config));
  const std::vector<Tensor> want = expected_tensors(w.config);
  for (const Tensor& e : want) {
    const Tensor* t = w.find(e.name);
    if (t == nullptr) return Status::error("missing tensor " + e.name);
    if (t->shape != e.shape) {
      return Status::error("tensor " + e.name + " has shape " + shape_text(t->shape) +
                           " but config wants " + shape_text(e.shape));
    }
    std::uint64_t count = 1;
    for (std::uint64_t d : t->shape) count *= d;
    if (t->data.size() != count) {
      return Status::error("tensor " + e.name + " holds " + std::to_string(t->data.size()) +
                           " values but its shape needs " + std::to_string(count));
    }
    for (std::size_t i = 0; i < t->data.size(); ++i) {
      if (!std::isfinite(t->data[i])) {
        return Status::error("tensor " + e.name + " value " + std::to_string(i) + " is not finite");
      }
    }
  }
  std::set<std::string> names;
  for (const Tensor& t : w.tensors) {
    if (!names.insert(t.name).second) return Status::error("duplicate tensor " + t.name);
    bool known = false;
    for (const Tensor& e : want) known = known || e.name == t.name;
    if (!known) return Status::error("unexpected tensor " + t.name);
  }
  return Status::ok();
}

std::string config_to_json(const ModelConfig& c) {
  auto sa = [](const SetAbstractionConfig& s) {
    return nlohmann::json{{"centroids", s.centroids},
                          {"radius", float_json(s.radius)},
                          {"neighbours", s.neighbours},
                          {"mlp", s.mlp}};
  };
  nlohmann::json j{{"model", c.model},
                   {"version", c.version},
                   {"n_object_points", c.n_object_points},
                   {"n_env_points", c.n_env_points},
                   {"param_dim", c.param_dim},
                   {"sa1", sa(c.sa1)},
                   {"sa2", sa(c.sa2)},
                   {"sa3_mlp", c.sa3_mlp},
                   {"head", c.head},
                   {"dynamics_head", c.dynamics_head},
                   {"contact_relative", c.contact_relative}};
  return j.dump();
}

Status config_from_json(const std::string& text, ModelConfig* out) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object())
    return Status::error("bad config JSON: not a JSON object");
  ModelConfig c;
  // Every key is required; a missing or mistyped one is named.
  auto get = [](const nlohmann::json& obj, const std::string& path, const char* key,
                auto* value) -> Status {
    if (!obj.contains(key)) return Status::error("bad config JSON: missing key " + path + key);
    try {
      obj.at(key).get_to(*value);
    } catch (const nlohmann::json::exception&) {
      return Status::error("bad config JSON: key " + path + key + " has the wrong type");
    }
    return Status::ok();
  };
  auto get_sa = [&](const char* key, SetAbstractionConfig* sa) -> Status {
    if (!j.contains(key) || !j.at(key).is_object()) {
      return Status::error(std::string("bad config JSON: missing object ") + key);
    }
    const nlohmann::json& s = j.at(key);
    const std::string p = std::string(key) + ".";
    PIVOT_RETURN_IF_ERROR(get(s, p, "centroids", &sa->centroids));
    double radius = 0.0;
    PIVOT_RETURN_IF_ERROR(get(s, p, "radius", &radius));
    sa->radius = static_cast<float>(radius);
    PIVOT_RETURN_IF_ERROR(get(s, p, "neighbours", &sa->neighbours));
    return get(s, p, "mlp", &sa->mlp);
  };
  PIVOT_RETURN_IF_ERROR(get(j, "", "model", &c.model));
  PIVOT_RETURN_IF_ERROR(get(j, "", "version", &c.version));
  PIVOT_RETURN_IF_ERROR(get(j, "", "n_object_points", &c.n_object_points));
  PIVOT_RETURN_IF_ERROR(get(j, "", "n_env_points", &c.n_env_points));
  PIVOT_RETURN_IF_ERROR(get(j, "", "param_dim", &c.param_dim));
  PIVOT_RETURN_IF_ERROR(get_sa("sa1", &c.sa1));
  PIVOT_RETURN_IF_ERROR(get_sa("sa2", &c.sa2));
  PIVOT_RETURN_IF_ERROR(get(j, "", "sa3_mlp", &c.sa3_mlp));
  PIVOT_RETURN_IF_ERROR(get(j, "", "head", &c.head));
  PIVOT_RETURN_IF_ERROR(get(j, "", "dynamics_head", &c.dynamics_head));
  // Optional (weight files and configs written before it have no such key).
  if (j.contains("contact_relative"))
    PIVOT_RETURN_IF_ERROR(get(j, "", "contact_relative", &c.contact_relative));
  *out = std::move(c);
  return Status::ok();
}

std::vector<std::uint8_t> serialize_weights(const WeightFile& w) {
  std::vector<std::uint8_t> out(kMagic, kMagic + 8);
  put_u32(&out, kVersion);
  const std::string json = config_to_json(w.config);
  put_u32(&out, static_cast<std::uint32_t>(json.size()));
  out.insert(out.end(), json.begin(), json.end());
  put_u32(&out, static_cast<std::uint32_t>(w.tensors.size()));
  for (const Tensor& t : w.tensors) {
    put_u32(&out, static_cast<std::uint32_t>(t.name.size()));
    out.insert(out.end(), t.name.begin(), t.name.end());
    put_u32(&out, static_cast<std::uint32_t>(t.shape.size()));
    for (std::uint64_t d : t.shape) put_u64(&out, d);
    put_u32(&out, 0);  // dtype f32
    for (float v : t.data) {
      std::uint32_t bits;
      std::memcpy(&bits, &v, 4);
      put_u32(&out, bits);
    }
  }
  put_u32(&out, logs::crc32(out.data(), out.size()));
  return out;
}

Status parse_weights(const std::uint8_t* data, std::size_t size, WeightFile* out) {
  Reader r(data, size);
  const std::uint8_t* magic = nullptr;
  PIVOT_RETURN_IF_ERROR(r.bytes(8, &magic, "magic"));
  if (std::memcmp(magic, kMagic, 8) != 0) {
    return Status::error(
        "wrong magic at offset 0: not a pivot weight file (expected \"PIVOTNN\\0\")");
  }
  std::uint32_t version = 0;
  PIVOT_RETURN_IF_ERROR(r.u32(&version, "format version"));
  if (version != kVersion) {
    return Status::error("unsupported weight file version " + std::to_string(version) +
                         " (this build reads 1)");
  }
  // The checksum covers everything before the last 4 bytes; check it before trusting lengths.
  if (size < 8 + 4 + 4 + 4 + 4) {
    return Status::error("truncated weight file at offset " + std::to_string(size) + " (file of " +
                         std::to_string(size) + " bytes is shorter than any header)");
  }
  std::uint32_t stored_crc = 0;
  for (int i = 0; i < 4; ++i)
    stored_crc |= static_cast<std::uint32_t>(data[size - 4 + i]) << (8 * i);
  const std::size_t body = size - 4;
  Reader b(data, body);
  const std::uint8_t* skip = nullptr;
  (void)b.bytes(12, &skip, "header");
  std::uint32_t config_len = 0;
  PIVOT_RETURN_IF_ERROR(b.u32(&config_len, "config length"));
  const std::uint8_t* config_bytes = nullptr;
  PIVOT_RETURN_IF_ERROR(b.bytes(config_len, &config_bytes, "config JSON"));
  WeightFile w;
  std::uint32_t count = 0;
  PIVOT_RETURN_IF_ERROR(b.u32(&count, "tensor count"));
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::string which = "tensor " + std::to_string(i);
    Tensor t;
    std::uint32_t name_len = 0;
    PIVOT_RETURN_IF_ERROR(b.u32(&name_len, which + " name length"));
    const std::uint8_t* name = nullptr;
    PIVOT_RETURN_IF_ERROR(b.bytes(name_len, &name, which + " name"));
    t.name.assign(reinterpret_cast<const char*>(name), name_len);
    std::uint32_t rank = 0;
    PIVOT_RETURN_IF_ERROR(b.u32(&rank, "tensor " + t.name + " rank"));
    if (rank > 8) {
      return Status::error("tensor " + t.name + " has rank " + std::to_string(rank) +
                           " at offset " + std::to_string(b.offset() - 4) + " (at most 8)");
    }
    std::uint64_t values = 1;
    for (std::uint32_t d = 0; d < rank; ++d) {
      std::uint64_t dim = 0;
      PIVOT_RETURN_IF_ERROR(b.u64(&dim, "tensor " + t.name + " dims"));
      if (dim > (std::uint64_t{1} << 32) || (dim && values > (std::uint64_t{1} << 40) / dim)) {
        return Status::error("tensor " + t.name + " dimension " + std::to_string(dim) +
                             " is implausibly large");
      }
      values *= dim;
      t.shape.push_back(dim);
    }
    std::uint32_t dtype = 0;
    PIVOT_RETURN_IF_ERROR(b.u32(&dtype, "tensor " + t.name + " dtype"));
    if (dtype != 0) {
      return Status::error("unsupported dtype " + std::to_string(dtype) + " for tensor " + t.name +
                           " (only 0 = f32)");
    }
    const std::uint8_t* raw = nullptr;
    PIVOT_RETURN_IF_ERROR(b.bytes(values * 4, &raw, "tensor " + t.name + " data"));
    t.data.resize(values);
    for (std::uint64_t k = 0; k < values; ++k) {
      std::uint32_t bits = 0;
      for (int q = 0; q < 4; ++q) bits |= static_cast<std::uint32_t>(raw[4 * k + q]) << (8 * q);
      std::memcpy(&t.data[k], &bits, 4);
    }
    w.tensors.push_back(std::move(t));
  }
  if (b.offset() != body) {
    return Status::error("weight file has " + std::to_string(body - b.offset()) +
                         " unexpected bytes at offset " + std::to_string(b.offset()) +
                         " before the checksum");
  }
  const std::uint32_t crc = logs::crc32(data, body);
  if (crc != stored_crc) {
    return Status::error("checksum mismatch: file says " + hex32(stored_crc) + ", contents give " +
                         hex32(crc));
  }
  PIVOT_RETURN_IF_ERROR(config_from_json(
      std::string(reinterpret_cast<const char*>(config_bytes), config_len), &w.config));
  PIVOT_RETURN_IF_ERROR(validate_weights(w));
  *out = std::move(w);
  return Status::ok();
}

Status save_weights(const WeightFile& w, const std::string& path) {
  PIVOT_RETURN_IF_ERROR(validate_weights(w).with_context("not saving " + path));
  const std::vector<std::uint8_t> bytes = serialize_weights(w);
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return Status::error("cannot open " + path + " for writing");
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  f.close();
  if (!f) return Status::error("writing " + path + " failed");
  return Status::ok();
}

Status load_weights(const std::string& path, WeightFile* out) {
  // Only regular files (a device file would be read until memory runs out), up to 1 GiB.
  constexpr off_t kMaxWeightFileBytes = off_t{1} << 30;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode))
      return Status::error("weight file " + path + " is not a regular file");
    if (st.st_size > kMaxWeightFileBytes)
      return Status::error("weight file " + path + " is larger than " +
                           std::to_string(kMaxWeightFileBytes) + " bytes");
  }
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::error("cannot open weight file " + path);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)),
                                  std::istreambuf_iterator<char>());
  return parse_weights(bytes.data(), bytes.size(), out).with_context(path);
}

WeightFile random_weights(const ModelConfig& config, std::uint64_t seed) {
  WeightFile w;
  w.config = config;
  w.tensors = expected_tensors(config);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  for (Tensor& t : w.tensors) {
    std::uint64_t n = 1;
    for (std::uint64_t d : t.shape) n *= d;
    const float scale =
        t.shape.size() == 2 ? 0.5f * std::sqrt(6.0f / static_cast<float>(t.shape[1])) : 0.05f;
    t.data.resize(n);
    for (float& v : t.data) v = scale * unit(rng);
  }
  return w;
}

}  // namespace pivot::inference
