#include "pivot/train/dataset.hpp"

#include <cmath>
#include <filesystem>

#include "pivot/PreconditionSample.pb.h"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/recorder.hpp"

namespace pivot::train {

namespace {

Status check_points(const std::vector<float>& xyz, const char* name) {
  if (xyz.empty()) return Status::error(std::string(name) + " is empty");
  if (xyz.size() % 3 != 0) {
    return Status::error(std::string(name) + " has " + std::to_string(xyz.size()) +
                         " floats, not a multiple of 3");
  }
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    if (!std::isfinite(xyz[i])) {
      return Status::error(std::string(name) + " point " + std::to_string(i / 3) +
                           " is not finite");
    }
  }
  return Status::ok();
}

template <std::size_t N>
Status check_finite(const std::array<float, N>& v, const char* name) {
  for (std::size_t i = 0; i < N; ++i) {
    if (!std::isfinite(v[i]))
      return Status::error(std::string(name) + "[" + std::to_string(i) + "] is not finite");
  }
  return Status::ok();
}

template <std::size_t N, typename Repeated>
Status copy_fixed(const Repeated& from, std::array<float, N>& to, const char* name) {
  if (static_cast<std::size_t>(from.size()) != N) {
    return Status::error(std::string(name) + " has " + std::to_string(from.size()) +
                         " floats, not " + std::to_string(N));
  }
  for (std::size_t i = 0; i < N; ++i) to[i] = from[static_cast<int>(i)];
  return Status::ok();
}

Status from_message(const pivot::PreconditionSample& m, Sample& s) {
  s.scene_id = m.scene_id();
  s.object_xyz.assign(m.object_xyz().begin(), m.object_xyz().end());
  s.env_xyz.assign(m.env_xyz().begin(), m.env_xyz().end());
  PIVOT_RETURN_IF_ERROR(copy_fixed(m.param(), s.param, "param"));
  if (m.label() > 1) return Status::error("label is " + std::to_string(m.label()) + ", not 0 or 1");
  s.label = static_cast<int>(m.label());
  s.has_reached_delta = m.reached_delta_size() != 0;
  if (s.has_reached_delta)
    PIVOT_RETURN_IF_ERROR(copy_fixed(m.reached_delta(), s.reached_delta, "reached_delta"));
  PIVOT_RETURN_IF_ERROR(copy_fixed(m.object_scale(), s.object_scale, "object_scale"));
  s.object_name = m.object_name();
  return check_sample(s);
}

void to_message(const Sample& s, pivot::PreconditionSample& m) {
  m.Clear();
  m.set_scene_id(s.scene_id);
  m.mutable_object_xyz()->Add(s.object_xyz.begin(), s.object_xyz.end());
  m.mutable_env_xyz()->Add(s.env_xyz.begin(), s.env_xyz.end());
  m.mutable_param()->Add(s.param.begin(), s.param.end());
  m.set_label(static_cast<std::uint32_t>(s.label));
  if (s.has_reached_delta)
    m.mutable_reached_delta()->Add(s.reached_delta.begin(), s.reached_delta.end());
  m.mutable_object_scale()->Add(s.object_scale.begin(), s.object_scale.end());
  m.set_object_name(s.object_name);
}

}  // namespace

Status check_sample(const Sample& s) {
  PIVOT_RETURN_IF_ERROR(check_points(s.object_xyz, "object_xyz"));
  PIVOT_RETURN_IF_ERROR(check_points(s.env_xyz, "env_xyz"));
  PIVOT_RETURN_IF_ERROR(check_finite(s.param, "param"));
  if (s.label != 0 && s.label != 1)
    return Status::error("label is " + std::to_string(s.label) + ", not 0 or 1");
  if (s.has_reached_delta) PIVOT_RETURN_IF_ERROR(check_finite(s.reached_delta, "reached_delta"));
  for (int i = 0; i < 3; ++i) {
    if (!(s.object_scale[i] > 0.0f) || !std::isfinite(s.object_scale[i])) {
      return Status::error("object_scale[" + std::to_string(i) + "] is " +
                           std::to_string(s.object_scale[i]) + ", not a positive number");
    }
  }
  return Status::ok();
}

bool ScaleSplit::is_test(const Sample& s) const {
  for (float v : s.object_scale) {
    if (v < low || v > high) return true;
  }
  return false;
}

struct ShardWriter::Impl {
  logs::Recorder recorder;
  pivot::PreconditionSample message;
  bool open = false;
};

ShardWriter::ShardWriter() : impl_(std::make_unique<Impl>()) {}
ShardWriter::~ShardWriter() {
  if (impl_->open) (void)impl_->recorder.close();
}

Status ShardWriter::open(const std::string& path) {
  if (impl_->open) return Status::error("shard writer already open");
  PIVOT_RETURN_IF_ERROR(impl_->recorder.open(path));
  impl_->open = true;
  written_ = 0;
  return Status::ok();
}

Status ShardWriter::write(const Sample& sample) {
  if (!impl_->open) return Status::error("shard writer is not open");
  PIVOT_RETURN_IF_ERROR(check_sample(sample).with_context("sample " + std::to_string(written_)));
  to_message(sample, impl_->message);
  PIVOT_RETURN_IF_ERROR(impl_->recorder.write(kSampleTopic, impl_->message, written_));
  ++written_;
  return Status::ok();
}

Status ShardWriter::close() {
  if (!impl_->open) return Status::ok();
  impl_->open = false;
  return impl_->recorder.close();
}

Status read_shard(const std::string& path, const std::function<bool(Sample&&)>& on_sample) {
  if (!std::filesystem::exists(path)) return Status::error(path + ": no such file");
  logs::McapReader reader;
  PIVOT_RETURN_IF_ERROR(reader.open(path).with_context(path));
  const logs::Channel* channel = nullptr;
  for (const auto& [id, c] : reader.channels()) {
    if (c.topic == kSampleTopic) channel = &c;
  }
  if (channel == nullptr)
    return Status::error(path + ": no channel on " + std::string(kSampleTopic));
  const auto schema = reader.schemas().find(channel->schema_id);
  const std::string type = schema == reader.schemas().end() ? "no schema" : schema->second.name;
  if (type != kSampleSchema) {
    return Status::error(path + ": channel " + std::string(kSampleTopic) + " carries " + type +
                         ", not " + kSampleSchema);
  }
  logs::ReadMessagesOptions options;
  options.topics = {kSampleTopic};
  pivot::PreconditionSample message;
  Status failure;
  std::uint64_t index = 0;
  const Status read = reader.read_messages(options, [&](const logs::MessageEvent& e) {
    const std::string where = path + ": message " + std::to_string(index);
    ++index;
    if (!message.ParseFromArray(e.message.data.data(), static_cast<int>(e.message.data.size()))) {
      failure = Status::error(where + " does not decode as " + std::string(kSampleSchema));
      return false;
    }
    Sample sample;
    failure = from_message(message, sample).with_context(where);
    if (!failure.is_ok()) return false;
    return on_sample(std::move(sample));
  });
  PIVOT_RETURN_IF_ERROR(read.with_context(path));
  return failure;
}

Status read_dataset(const std::vector<std::string>& paths, std::vector<Sample>& out) {
  for (const std::string& p : paths) {
    PIVOT_RETURN_IF_ERROR(read_shard(p, [&](Sample&& s) {
      out.push_back(std::move(s));
      return true;
    }));
  }
  return Status::ok();
}

}  // namespace pivot::train
