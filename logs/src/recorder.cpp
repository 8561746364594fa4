#include "pivot/logs/recorder.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/message.h>

#include <set>
#include <vector>

namespace pivot::logs {

namespace {

// Adds `file` after everything it imports, once each.
void add_with_dependencies(const google::protobuf::FileDescriptor& file,
                           std::set<std::string>& seen, google::protobuf::FileDescriptorSet& set) {
  if (!seen.insert(file.name()).second) return;
  for (int i = 0; i < file.dependency_count(); ++i)
    add_with_dependencies(*file.dependency(i), seen, set);
  file.CopyTo(set.add_file());
}

}  // namespace

Bytes file_descriptor_set(const google::protobuf::Descriptor& descriptor) {
  google::protobuf::FileDescriptorSet set;
  std::set<std::string> seen;
  add_with_dependencies(*descriptor.file(), seen, set);
  const std::string bytes = set.SerializeAsString();
  return Bytes(bytes.begin(), bytes.end());
}

Recorder::Recorder() = default;
Recorder::~Recorder() = default;

Status Recorder::open(const std::string& path, WriterOptions options) {
  return writer_.open(path, std::move(options)).with_context("opening log " + path);
}

Status Recorder::open(Sink& sink, WriterOptions options) {
  return writer_.open(sink, std::move(options));
}

Status Recorder::channel_for(std::string_view topic, const google::protobuf::Descriptor& d,
                             TopicState*& out) {
  if (auto it = topics_.find(topic); it != topics_.end()) {
    if (it->second.type != d.full_name()) {
      return Status::error("topic \"" + std::string(topic) + "\" carries " + it->second.type +
                           ", not " + d.full_name());
    }
    out = &it->second;
    return Status::ok();
  }
  std::uint16_t schema_id = 0;
  if (auto s = schemas_.find(d.full_name()); s != schemas_.end()) {
    schema_id = s->second;
  } else {
    const Bytes fds = file_descriptor_set(d);
    PIVOT_RETURN_IF_ERROR(writer_.add_schema(d.full_name(), "protobuf", fds, schema_id));
    schemas_.emplace(d.full_name(), schema_id);
  }
  TopicState state{0, d.full_name(), 0};
  PIVOT_RETURN_IF_ERROR(writer_.add_channel(schema_id, topic, "protobuf", {}, state.channel_id));
  out = &topics_.emplace(std::string(topic), std::move(state)).first->second;
  return Status::ok();
}

Status Recorder::write(std::string_view topic, const google::protobuf::Message& message,
                       std::uint64_t log_time_ns) {
  return write(topic, message, log_time_ns, log_time_ns);
}

Status Recorder::write(std::string_view topic, const google::protobuf::Message& message,
                       std::uint64_t log_time_ns, std::uint64_t publish_time_ns) {
  TopicState* t = nullptr;
  PIVOT_RETURN_IF_ERROR(channel_for(topic, *message.GetDescriptor(), t));
  if (!message.SerializeToString(&buffer_)) {
    return Status::error("cannot serialize " + message.GetTypeName() + " for topic " +
                         std::string(topic));
  }
  const ByteView data(reinterpret_cast<const std::uint8_t*>(buffer_.data()), buffer_.size());
  return writer_.write({t->channel_id, t->sequence++, log_time_ns, publish_time_ns, data});
}

}  // namespace pivot::logs
