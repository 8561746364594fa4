// Internal: Fast DDS participant and QoS set-up shared by the server and client.
#pragma once

#include <cstdint>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <string>
#include <string_view>

#include "pivot/dds/transport.hpp"

namespace pivot::dds::internal {

/// Participant QoS for the options: transports, buffers, announcement period, lease duration.
eprosima::fastdds::dds::DomainParticipantQos participant_qos(const TransportOptions& options,
                                                             const std::string& name);
/// Creates the participant (nullptr on failure).
eprosima::fastdds::dds::DomainParticipant* create_participant(const TransportOptions& options,
                                                              const std::string& name);
/// Deletes every entity of the participant, then the participant.
void destroy_participant(eprosima::fastdds::dds::DomainParticipant* participant);

/// The four topics of the service on one participant, their types and the reply filter's class
/// registered. Pointers owned by the participant.
struct Topics {
  eprosima::fastdds::dds::Topic* request = nullptr;
  eprosima::fastdds::dds::Topic* reply = nullptr;
  eprosima::fastdds::dds::Topic* health = nullptr;
  eprosima::fastdds::dds::Topic* metrics = nullptr;
};
/// Registers the types and creates the topics; the error names what could not be created.
[[nodiscard]] logs::Status create_topics(eprosima::fastdds::dds::DomainParticipant* participant,
                                         Topics* out);
/// Whether a serialized ScoreReply (with its 4-byte encapsulation header) carries `client_id`, read
/// in place; true also for data too short or malformed to tell (the reader then decides).
[[nodiscard]] bool reply_may_be_for(const unsigned char* data, std::uint32_t length,
                                    std::string_view client_id);

/// A client id the reply filter can hold: no quote ('), since its parameter is a quoted string.
[[nodiscard]] logs::Status check_client_id(const std::string& client_id);

/// The reply topic filtered on `client_id = '<id>'` (pivot's own filter class, see
/// transport.cpp): the server's reply writer evaluates the filter before sending (writer-side
/// filtering), so a client receives only its own replies.
/// Errors name the client id (a quote in it cannot be written in a DDS-SQL literal).
[[nodiscard]] logs::Status create_reply_filter(
    eprosima::fastdds::dds::DomainParticipant* participant, eprosima::fastdds::dds::Topic* reply,
    const std::string& client_id, eprosima::fastdds::dds::ContentFilteredTopic** out);

/// Reliable, volatile, KEEP_LAST(depth) with reallocating history (unbounded sequences).
eprosima::fastdds::dds::DataWriterQos stream_writer_qos(int depth);
eprosima::fastdds::dds::DataReaderQos stream_reader_qos(int depth);
/// Reliable, transient-local KEEP_LAST(1): the health topic.
eprosima::fastdds::dds::DataWriterQos latched_writer_qos();
eprosima::fastdds::dds::DataReaderQos latched_reader_qos();

/// "<hostname>-<pid>".
std::string host_pid();

}  // namespace pivot::dds::internal
