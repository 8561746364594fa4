// Recorder: the log every pivot stage writes through. Protobuf messages go to an MCAP file, one
// channel per topic, each channel's schema the message's FileDescriptorSet (with its imports), so a
// Foxglove-style viewer decodes everything from the file alone.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include "pivot/logs/mcap_records.hpp"
#include "pivot/logs/mcap_writer.hpp"
#include "pivot/logs/status.hpp"

namespace google::protobuf {
class Descriptor;
class Message;
}  // namespace google::protobuf

namespace pivot::logs {

// The serialized google.protobuf.FileDescriptorSet of `descriptor`'s file and everything it
// imports, dependencies first, as MCAP's "protobuf" schema encoding asks.
[[nodiscard]] Bytes file_descriptor_set(const google::protobuf::Descriptor& descriptor);

// Not copyable or movable (owns the writer). Times are nanoseconds of log (simulated) time.
class Recorder {
 public:
  Recorder();
  ~Recorder();  // closes the log if close() was not called
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  Status open(const std::string& path, WriterOptions options = {});
  Status open(Sink& sink, WriterOptions options = {});

  // Writes `message` on `topic`; the first write on a topic creates its channel. Writing another
  // message type on an existing topic is an error naming both types.
  Status write(std::string_view topic, const google::protobuf::Message& message,
               std::uint64_t log_time_ns);
  Status write(std::string_view topic, const google::protobuf::Message& message,
               std::uint64_t log_time_ns, std::uint64_t publish_time_ns);
  Status attach(const Attachment& attachment) { return writer_.write_attachment(attachment); }
  Status metadata(const Metadata& metadata) { return writer_.write_metadata(metadata); }
  Status close() { return writer_.close(); }

  [[nodiscard]] const McapWriter& writer() const { return writer_; }

 private:
  struct TopicState {
    std::uint16_t channel_id = 0;
    std::string type;
    std::uint32_t sequence = 0;
  };
  Status channel_for(std::string_view topic, const google::protobuf::Descriptor& d,
                     TopicState*& out);

  McapWriter writer_;
  std::map<std::string, TopicState, std::less<>> topics_;
  std::map<std::string, std::uint16_t, std::less<>> schemas_;
  std::string buffer_;
};

}  // namespace pivot::logs
